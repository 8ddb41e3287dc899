"""Weld-aware rules of the pouch films: every drawn bond line is the centre of a weld
``bond_width_mm`` wide (per bond process of the layer's material, :meth:`Material.weld_width_mm`).

- ``min_channel_width``: a channel's open passage is its drawn width less one weld width (half
  from each wall).
- ``min_bond`` and ``channel_clearance``: the clear (unwelded) film between two neighbouring
  welds is the distance between their centre lines less half of each weld: pouch and channel
  walls weld by ``bond``, windows and alignment holes by ``cut_bond``.
- ``release_clearance``: the clear film between any pouch or channel weld and the melt of the
  release film cut along the part edge (as wide as its setting's weld). Where a channel's own
  port crosses the outline (an edge port, whose mouth is cut open there), its welds within
  the port and within reach of the crossing are exempt.
- ``seal_lines``: each pouch's seal weld(s) lie inside its seal margin, and a double seal leaves
  clear film between its two welds.

Edges are measured here only against the release cut, so a design too close to the part edge
fails ``release_clearance`` and nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from laminate.design.release_settings import release_weld_width_mm
from laminate.design.stack import Layer
from laminate.layout.base.joint_sizes import WINDOW_CLEARANCE_MM
from laminate.layout.layers.seals import second_seal_lines
from laminate.layout.routes.channels import Channel
from laminate.rules.checks import RULES, RuleResult, _Context, _Rule
from laminate.rules.widths import WIDTH_CAP_FACTOR, narrowest_widths, thin_spot, width_resolution

# Slack for "on the port" when looking for a mouth's crossings with the outline, mm.
_ON_TOL_MM = 1e-6
# Which process welds each kind of open region's edge in a pouch layer.
WELD_OF_KIND = {"pouch": "bond", "channel": "bond", "window": "cut_bond", "hole": "cut_bond"}


def _weld(ctx: _Context, layer: Layer, kind: str) -> float:
    return ctx.design.material_of(layer).weld_width_mm(WELD_OF_KIND[kind])  # type: ignore[arg-type]


def _seals(ctx: _Context) -> dict[tuple[str, str], list[LineString]]:
    """(joint, face) -> its second seal lines (empty for a single seal), measured once."""
    if "seals" not in ctx.memo:
        seals: dict[tuple[str, str], list[LineString]] = {(c.joint, c.face): [] for c in ctx.lam.channels}
        for face in ("top", "bottom"):
            for joint, line in second_seal_lines(ctx.lam.layouts, ctx.lam.channels_on(face)):
                seals[(joint, face)].append(line)
        ctx.memo["seals"] = seals
    return ctx.memo["seals"]


def _face_of(ctx: _Context, layer: Layer) -> str:
    return "top" if ctx.design.layers.index(layer) < ctx.design.layers.index(ctx.rigid) else "bottom"


# Boundary pieces of everything open in a pouch layer, for bond measurements. Each piece has an
# owner (pieces of one owner are one open region and never bond to each other) and a kind.
@dataclass(frozen=True)
class _Pieces:
    lines: np.ndarray
    owner: np.ndarray
    kind: np.ndarray
    face: np.ndarray
    label: list[str]


def _segments(geometry: BaseGeometry) -> np.ndarray:
    """Every edge of every ring of a (multi)polygon, or of every line, as a two-point line."""
    out: list[np.ndarray] = []
    parts = shapely.get_parts(geometry)
    paths = [g for g in parts if isinstance(g, LineString)] + list(shapely.get_rings(parts))
    for path in paths:
        coords = shapely.get_coordinates(path)
        pairs = np.stack([coords[:-1], coords[1:]], axis=1)
        out.append(cast(np.ndarray, shapely.linestrings(pairs)))  # an N x 2 x 2 array gives an array of N lines
    return np.concatenate(out) if out else np.zeros(0, dtype=object)


def _open_pieces(ctx: _Context) -> _Pieces:
    lines: list[np.ndarray] = []
    owner: list[np.ndarray] = []
    kind: list[np.ndarray] = []
    face: list[np.ndarray] = []
    label: list[str] = []

    def add(geometry: BaseGeometry, own: int, what: str, on_face: str, interior: Polygon | None = None) -> None:
        segs = _segments(geometry)
        lines.append(segs)
        owner.append(np.full(len(segs), own))
        if interior is not None:  # the pouch's own edges, the rest is channel and port
            on = shapely.covers(interior.exterior.buffer(1e-7), segs)
            kind.append(np.where(on, "pouch", "channel"))
        else:
            kind.append(np.full(len(segs), what))
        face.append(np.full(len(segs), on_face))

    def owner_of(text: str) -> int:
        label.append(text)
        return len(label) - 1

    seals = _seals(ctx)
    for c in ctx.lam.channels:
        own = owner_of(f"joint {c.joint!r}")
        add(ctx.systems[(c.joint, c.face)], own, "", c.face, ctx.lam.layouts[c.joint].pouch_bonds[c.face])
        for line in seals[(c.joint, c.face)]:
            add(line, own, "pouch", c.face)
    for (joint, pad_face), pad in sorted(ctx.lam.sensor_pads.items()):
        add(pad.buffer(WINDOW_CLEARANCE_MM, join_style="mitre"), owner_of(f"sensor window of joint {joint!r}"), "window",
            pad_face)
    for i, hole in enumerate(ctx.lam.holes):
        add(Point(hole.centre).buffer(hole.radius_mm, quad_segs=16), owner_of(f"alignment hole {i + 1}"), "hole", "both")
    return _Pieces(np.concatenate(lines), np.concatenate(owner), np.concatenate(kind), np.concatenate(face), label)


def _piece_name(pieces: _Pieces, index: int) -> str:
    kind = pieces.kind[index]
    label = pieces.label[int(pieces.owner[index])]
    return f"{kind} of {label}" if kind in ("pouch", "channel") else label


def _bond_pairs(pieces: _Pieces, search: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs of pieces of different owners within ``search`` of each other, and their distances.

    The tree is asked for envelope neighbours (each piece's bounds widened by ``search``: what a
    ``dwithin`` query walks, in the same order) and the exact distance test runs only on pairs of
    different owners: most neighbours are a channel's own other wall, 85 % of them on a long chain."""
    tree = shapely.STRtree(pieces.lines)
    x0, y0, x1, y1 = shapely.bounds(pieces.lines).T
    left, right = tree.query(shapely.box(x0 - search, y0 - search, x1 + search, y1 + search))
    keep = (left < right) & (pieces.owner[left] != pieces.owner[right])
    left, right = left[keep], right[keep]
    near = shapely.dwithin(pieces.lines[left], pieces.lines[right], search)
    left, right = left[near], right[near]
    dist = shapely.distance(pieces.lines[left], pieces.lines[right])
    return left, right, dist


def _layer_lands(ctx: _Context, layer: Layer, pieces: _Pieces, left: np.ndarray, right: np.ndarray,
                 dist: np.ndarray) -> np.ndarray:
    """The clear film between the welds of each pair of pieces on ``layer``, mm."""
    if not len(left):
        return np.zeros(0)
    kinds, index = np.unique(pieces.kind, return_inverse=True)  # half a weld per piece, by its kind
    half = np.array([_weld(ctx, layer, str(kind)) / 2.0 for kind in kinds])[index.ravel()]
    return dist - half[left] - half[right]


def _bond_rules(ctx: _Context) -> tuple[RuleResult, RuleResult]:
    seal = _Rule("min_bond", RULES["min_bond"], " mm")
    chan = _Rule("channel_clearance", RULES["channel_clearance"], " mm")
    if not ctx.lam.channels:
        return seal.result("no pouches"), chan.result("no channels")
    pieces = _open_pieces(ctx)
    reach = max(
        ctx.rules_of(layer).min_bond_land_mm + max(_weld(ctx, layer, k) for k in WELD_OF_KIND) for layer in ctx.pouch_layers
    )
    left, right, dist = _bond_pairs(pieces, search=3.0 * reach)
    for layer in ctx.pouch_layers:
        face_name = "top" if ctx.design.layers.index(layer) < ctx.design.layers.index(ctx.rigid) else "bottom"
        limit = ctx.rules_of(layer).min_bond_land_mm
        land = _layer_lands(ctx, layer, pieces, left, right, dist)
        on_face = (pieces.face == "both") | (pieces.face == face_name)
        mask = on_face[left] & on_face[right]
        kl, kr = pieces.kind[left], pieces.kind[right]
        is_chan = mask & ((kl == "channel") | (kr == "channel"))
        is_seal = mask & ~is_chan & ((kl == "pouch") | (kr == "pouch"))
        for rule, selected in ((chan, is_chan), (seal, is_seal)):
            idx = np.nonzero(selected)[0]
            if not len(idx):  # nothing within reach: the land is at least the reach
                rule.add(3.0 * reach - max(_weld(ctx, layer, k) for k in WELD_OF_KIND), limit,
                         f"layer {layer.name}: no neighbouring weld within {3.0 * reach:.2f} mm")
                continue
            # per pair of owners, the narrowest land
            oa, ob = pieces.owner[left[idx]], pieces.owner[right[idx]]
            lo_own, hi_own = np.minimum(oa, ob), np.maximum(oa, ob)
            order = np.lexsort((land[idx], hi_own, lo_own))
            keys = lo_own[order] * (len(pieces.label) + 1) + hi_own[order]
            _, first = np.unique(keys, return_index=True)
            for k in idx[order[first]]:
                line = shapely.shortest_line(pieces.lines[left[k]], pieces.lines[right[k]])
                mid = line.interpolate(0.5, normalized=True)
                one, other = _piece_name(pieces, left[k]), _piece_name(pieces, right[k])
                if pieces.kind[right[k]] == ("channel" if rule is chan else "pouch"):
                    one, other = other, one
                detail = f"{dist[k]:.3f} mm between weld centre lines less {dist[k] - land[k]:.2f} mm of weld"
                where = lambda layer=layer, one=one, other=other, detail=detail, at=(mid.x, mid.y): (  # noqa: E731
                    f"layer {layer.name}: {one} to {other} ({detail}), {ctx.near(at)}"
                )
                rule.add(land[k], limit, where, (mid.x, mid.y))
    return seal.result("no neighbours within reach"), chan.result("no neighbours within reach")


def _bonds(ctx: _Context) -> tuple[RuleResult, RuleResult]:
    """The ``min_bond`` and ``channel_clearance`` results, measured together once."""
    if "bonds" not in ctx.memo:
        ctx.memo["bonds"] = _bond_rules(ctx)
    return ctx.memo["bonds"]


def min_bond(ctx: _Context) -> RuleResult:
    return _bonds(ctx)[0]


def channel_clearance(ctx: _Context) -> RuleResult:
    return _bonds(ctx)[1]


def min_channel_width(ctx: _Context) -> RuleResult:
    rule = _Rule("min_channel_width", RULES["min_channel_width"], " mm")
    measured: dict[tuple[str, float], np.ndarray] = {}  # layers of one face carry the same channels
    for layer in ctx.pouch_layers:
        face = _face_of(ctx, layer)
        channels = list(ctx.lam.channels_on(face))
        limit = ctx.rules_of(layer).min_channel_width_mm
        weld = _weld(ctx, layer, "channel")
        cap = WIDTH_CAP_FACTOR * (limit + weld)
        if (face, cap) not in measured:
            measured[(face, cap)] = narrowest_widths([c.polygon for c in channels], cap)
        drawn = measured[(face, cap)]
        for c, width in zip(channels, drawn, strict=True):
            passage = width - weld
            tol = width_resolution(cap)
            at = thin_spot(c.polygon, limit + weld) if passage < limit - tol else None
            where = f"layer {layer.name}: channel of joint {c.joint!r}, {width:.3f} mm drawn less a {weld:g} mm weld"
            rule.add(passage, limit, where, at, tol)
    return rule.result("no channels")


def _mouth_zone(channel: Channel, welds: BaseGeometry, edge: BaseGeometry, reach: float) -> BaseGeometry | None:
    """Where the channel's own port crosses the part edge (an edge port's mouth, which the
    blade opens after the release): the port and everything within ``reach`` of its welds' crossings."""
    port = channel.port.buffer(_ON_TOL_MM)
    if not channel.port.intersects(edge):
        return None
    crossings = welds.intersection(edge).intersection(port)
    return shapely.union_all([port, crossings.buffer(reach)]) if not crossings.is_empty else port


def release_clearance(ctx: _Context) -> RuleResult:
    rule = _Rule("release_clearance", RULES["release_clearance"], " mm")
    edge = ctx.outline.boundary
    within = ctx.outline.buffer(_ON_TOL_MM)
    melt = release_weld_width_mm(ctx.design)
    seals = _seals(ctx)
    # each channel system's welds, the same on every pouch layer of its face
    welds_of = {
        (c.joint, c.face): shapely.union_all([ctx.systems[(c.joint, c.face)].boundary, *seals[(c.joint, c.face)]])
        for c in ctx.lam.channels
    }
    for layer in ctx.pouch_layers:
        limit = ctx.rules_of(layer).release_clearance_mm
        weld = _weld(ctx, layer, "pouch")
        half = (weld + melt) / 2.0
        for c in ctx.lam.channels_on(_face_of(ctx, layer)):
            welds = welds_of[(c.joint, c.face)]
            exempt = _mouth_zone(c, welds, edge, limit + half)
            checked = welds.difference(exempt) if exempt is not None else welds
            if checked.is_empty:
                continue
            inside = within.covers(checked)
            near, on_edge = nearest_points(checked, edge)
            value = (float(near.distance(on_edge)) if inside else 0.0) - half
            at = ((near.x + on_edge.x) / 2.0, (near.y + on_edge.y) / 2.0)
            where = lambda layer=layer, c=c, at=at, d=value + half, half=half: (  # noqa: E731
                f"layer {layer.name}: welds of joint {c.joint!r} to the release cut ({d:.3f} mm between centre lines "
                f"less {half:.2f} mm of weld and melt), {ctx.near(at)}"
            )
            rule.add(value, limit, where, at)
    return rule.result("no pouches")


def seal_lines(ctx: _Context) -> RuleResult:
    rule = _Rule("seal_lines", RULES["seal_lines"], " mm")
    seals = _seals(ctx)
    for layer in ctx.pouch_layers:
        weld = _weld(ctx, layer, "pouch")
        land = ctx.rules_of(layer).min_bond_land_mm
        for c in ctx.lam.channels_on(_face_of(ctx, layer)):
            layout = ctx.lam.layouts[c.joint]
            # the seal margin as the spec draws it round the interior
            footprint = layout.pouch_interior.buffer(layout.joint.spec.pouch.seal_margin_mm, join_style="mitre")
            mine = seals[(c.joint, c.face)]
            first = layout.pouch_bonds[c.face].exterior  # the seal path round the interior
            outer = shapely.union_all(mine) if mine else first
            spot = outer.representative_point()
            inside = footprint.buffer(_ON_TOL_MM).covers(outer)
            room = (float(outer.distance(footprint.exterior)) if inside else 0.0) - weld / 2.0
            name = f"layer {layer.name}: pouch of joint {c.joint!r}"
            rule.add(room, 0.0, f"{name}: outer seal weld {room:.3f} mm inside the seal margin", (spot.x, spot.y))
            if mine:
                between = float(outer.distance(first)) - weld
                rule.add(between, land, f"{name}: {between:.3f} mm of clear film between its two seal welds", (spot.x, spot.y))
    return rule.result("no pouches")
