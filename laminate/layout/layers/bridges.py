"""Bridges: the tabs that hold each rigid link to the sheet's frame until the release cut.

The rigid layer's moat frees the part from the frame all round; each link keeps
``fixtures.bridges_per_link`` tabs across the moat. A tab goes on a straight stretch of the
link's own outline, square to it, from a little inside the link to a little into the frame, and
only where it really joins the two: its far end must lie in the frame (beyond the moat), and it
keeps clear of every gap and of every inside corner of the outline, where the moat of the other
edge would cut it free or leave it hanging on a sliver, and of every corner of the moat's own
edge by the rigid layer's smallest cut feature (where another edge's moat meets this one's, a
tab's far end would keep a tooth of moat thinner than a web, and a tab beside it a pocket of
moat narrower than a cut), and of the ports' mouths (a tube goes in
there once the release has cut the tab). Among the places that qualify, the first
tab goes in the middle of the link's longest qualifying stretch and each next one as far as
possible from those already placed. The ``bridges`` rule then checks, on the cut rigid sheet,
that each tab of each link really connects it to the frame.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.layout.linkage.links import FlatLinkage

# Overlap of a bridge into the link and the frame, mm, so the tab is solid material.
BRIDGE_OVERLAP_MM = 0.05
# Spacing of the places tried along each stretch of a link's outline, mm.
BRIDGE_STEP_MM = 0.25
# Inside corners are concave vertices turning by more than this, degrees (round-off turns less).
CONCAVE_DEG = 1.0
# Thinner than this, a strip the moat's opening takes off is the round-off of rebuilding an edge
# by two buffers (seen up to 0.2 um thick, along edges next to shallow corners), not a spike of
# moat, mm: far below any laser's resolution, far above float round-off.
ROUND_OFF_HAIRLINE_MM = 0.01


def moat_outer(design: Design, outline: Polygon) -> Polygon:
    """The outline grown by the moat: the part and its moat, cut free of the frame (mitred, as
    the outline's corners are). Where two offset edges nearly meet (over a narrow notch) a mitre
    leaves a spike of moat thinner than any cut; an opening by the rigid layer's smallest cut
    feature finds such spikes and they are taken off the grown outline, which keeps every other
    edge exactly. The opening rebuilds every edge of the moat, a hair off the outline's own
    where it has shallow corners, so what it loses is also hairlines along the edges; they are
    round-off, not spikes, and stay in the moat (taken off, one along the part's edge would
    leave a crack of uncut rigid layer across any gap that crosses it)."""
    grown = outline.buffer(design.fixtures.moat_mm, join_style="mitre")
    rigid = next(layer for layer in design.layers if layer.role == "rigid")
    r = design.material_of(rigid).rules.min_cut_feature_mm / 2.0
    band = grown.difference(outline)
    lost = band.difference(band.buffer(-r, join_style="mitre").buffer(r, join_style="mitre"))
    # what is thicker than a hairline, and within one of it (where a hairline runs into a spike)
    h = ROUND_OFF_HAIRLINE_MM / 2.0
    thick = lost.buffer(-h, join_style="mitre")
    if thick.is_empty:  # (GEOS cannot intersect with the empty collection it returns)
        return grown
    spikes = lost.intersection(thick.buffer(2.0 * h, join_style="mitre"))
    if spikes.area <= 1e-9:
        return grown
    moat = grown.difference(spikes)
    if isinstance(moat, Polygon):
        return moat
    return max((g for g in shapely.get_parts(moat) if isinstance(g, Polygon)), key=lambda g: g.area)


def _turns(polygon: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """The exterior's vertices, (n, 2), counter-clockwise, and the turn at each, degrees (left +)."""
    ring = shapely.get_coordinates(shapely.geometry.polygon.orient(polygon, 1.0).exterior)[:-1]
    prev = np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0)
    a, b = ring - prev, nxt - ring
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = (a * b).sum(axis=1)
    return ring, np.degrees(np.arctan2(cross, dot))


def _concave_vertices(outline: Polygon) -> np.ndarray:
    """The outline's inside corners, (n, 2)."""
    ring, turn = _turns(outline)
    return ring[turn < -CONCAVE_DEG]  # a counter-clockwise ring turns right at inside corners


def _corners(polygon: Polygon) -> BaseGeometry:
    """The exterior's corners, either way (round-off vertices on a straight edge turn less)."""
    ring, turn = _turns(polygon)
    return shapely.multipoints(ring[np.abs(turn) > CONCAVE_DEG])


# At most this many places are tried on one straight stretch (evenly spread).
MAX_PLACES_PER_EDGE = 60


@dataclass(frozen=True)
class _Keep:
    """What every tab keeps clear of, prepared once per linkage."""

    clear: BaseGeometry
    moat_outer: BaseGeometry
    moat_corners: BaseGeometry
    corner_reach_mm: float
    """how far a tab keeps from a corner of the moat's edge: the rigid layer's smallest cut feature"""


def _keep(design: Design, linkage: FlatLinkage, avoid: BaseGeometry | None = None) -> _Keep:
    fixtures = design.fixtures
    half = fixtures.bridge_width_mm / 2.0
    rigid = next(layer for layer in design.layers if layer.role == "rigid")
    web = design.material_of(rigid).rules.min_web_mm
    keep_clear = [j.gap.buffer(half + web) for j in linkage.joints]
    if avoid is not None and not avoid.is_empty:
        keep_clear.append(avoid.buffer(half))
    keep_clear += [Point(c).buffer(fixtures.moat_mm + half + web) for c in _concave_vertices(linkage.outline)]
    clear = shapely.union_all(keep_clear)
    moat = moat_outer(design, linkage.outline)
    corners = _corners(moat)
    for geometry in (clear, moat, corners):
        shapely.prepare(geometry)
    return _Keep(clear, moat, corners, design.material_of(rigid).rules.min_cut_feature_mm)


def bridge_candidates(
    design: Design, linkage: FlatLinkage, link: str, keep: _Keep | None = None
) -> list[tuple[tuple[int, int], Polygon]]:
    """Every tab that would truly hold ``link`` to the frame, along its outline in order, each
    with (stretch number, place number along the stretch)."""
    keep = keep or _keep(design, linkage)
    fixtures = design.fixtures
    outline = linkage.outline
    half = fixtures.bridge_width_mm / 2.0
    outer = fixtures.moat_mm + BRIDGE_OVERLAP_MM
    polygon = linkage.link(link).polygon
    on_outline = polygon.exterior.intersection(outline.exterior.buffer(1e-6))
    out: list[tuple[tuple[int, int], Polygon]] = []
    stretch = 0
    for piece in getattr(on_outline, "geoms", [on_outline]):
        if not isinstance(piece, LineString):
            continue
        coords = shapely.get_coordinates(piece)
        for p0, p1 in itertools.pairwise(coords):
            length = float(np.linalg.norm(p1 - p0))
            if length < 2 * half + 2 * BRIDGE_STEP_MM:
                continue
            along = (p1 - p0) / length
            normal = np.array((-along[1], along[0]))
            if outline.contains(Point(*(p0 + along * length / 2 + normal * 1e-3))):
                normal = -normal  # point out of the part
            count = min(math.floor((length - 2 * half) / BRIDGE_STEP_MM), MAX_PLACES_PER_EDGE)
            mids = p0 + along * (half + np.linspace(0.0, length - 2 * half, count + 2)[1:-1, None])
            corners = [(-half, -BRIDGE_OVERLAP_MM), (half, -BRIDGE_OVERLAP_MM), (half, outer), (-half, outer)]
            rings = np.stack([mids + along * a + normal * b for a, b in corners], axis=1)
            rects = np.asarray(shapely.polygons(rings))  # one polygon per row of rings
            ends = shapely.linestrings(np.stack([rings[:, 3], rings[:, 2]], axis=1))
            # a corner of the moat's edge inside a tab leaves it a tooth or strip of moat thinner
            # than a web at its far end (where another edge's moat meets this one's); one just
            # beside a tab leaves a pocket of moat between them narrower than a cut can be
            ok = np.asarray(~shapely.intersects(keep.clear, rects) & ~shapely.intersects(keep.moat_outer, ends)
                            & ~shapely.dwithin(keep.moat_corners, rects, keep.corner_reach_mm))
            out += [((stretch, k), r) for k, (r, good) in enumerate(zip(rects, ok, strict=True)) if good]
            stretch += 1
    return out


def place_bridges(design: Design, linkage: FlatLinkage, avoid: BaseGeometry | None = None) -> tuple[Polygon, ...]:
    """``bridges_per_link`` tabs per link: the first mid-way along its longest run of places,
    the others each as far as possible from those placed; none within ``avoid`` (the ports'
    mouths and the room round them for a tube)."""
    want = design.fixtures.bridges_per_link
    keep = _keep(design, linkage, avoid)
    bridges = []
    for link in linkage.links:
        candidates = bridge_candidates(design, linkage, link.name, keep)
        if not candidates:
            continue
        keys = [key for key, _ in candidates]
        rects = [rect for _, rect in candidates]
        centres = np.array([[r.centroid.x, r.centroid.y] for r in rects])
        runs, start = [], 0
        for i in range(1, len(keys) + 1):
            if i == len(keys) or keys[i] != (keys[i - 1][0], keys[i - 1][1] + 1):
                runs.append((start, i - 1))
                start = i
        longest = max(runs, key=lambda r: (round(float(np.linalg.norm(centres[r[1]] - centres[r[0]])), 6), -r[0]))
        chosen = [(longest[0] + longest[1]) // 2]
        while len(chosen) < want:
            d = np.min(np.linalg.norm(centres[:, None, :] - centres[chosen][None, :, :], axis=2), axis=1)
            best = int(np.argmax(d))
            if d[best] <= 2 * design.fixtures.bridge_width_mm:
                break  # no place left clear of the tabs already placed
            chosen.append(best)
        bridges += [rects[i] for i in sorted(chosen)]
    return tuple(bridges)


def bridge_tabs(
    design: Design, linkage: FlatLinkage, bridges: tuple[Polygon, ...], rigid_removed: BaseGeometry, sheet: Polygon
) -> dict[str, list[tuple[Polygon, BaseGeometry | None, str]]]:
    """For each link, its bridges as cut in the rigid sheet: (bridge, the tab of rigid material
    it leaves across the moat, or None with the reason it holds nothing)."""
    before = sheet.difference(rigid_removed)  # the cut rigid sheet, before the release
    frame = sheet.difference(moat_outer(design, linkage.outline))
    out: dict[str, list[tuple[Polygon, BaseGeometry | None, str]]] = {link.name: [] for link in linkage.links}
    tree = shapely.STRtree([link.polygon for link in linkage.links])
    for bridge in bridges:
        material = bridge.intersection(before)
        touching = [linkage.links[int(i)] for i in tree.query(bridge)
                    if bridge.intersection(linkage.links[int(i)].polygon).area > 1e-9]
        c = bridge.centroid
        where = f"bridge at ({c.x:.2f}, {c.y:.2f}) mm"
        for link in touching:
            parts = [g for g in getattr(material, "geoms", [material]) if isinstance(g, Polygon)]
            joined = [g for g in parts if g.intersection(link.polygon).area > 1e-9 and g.intersection(frame).area > 1e-9]
            if not joined:
                reason = "ends in the moat" if material.intersection(frame).area <= 1e-9 else "is cut through"
                out[link.name].append((bridge, None, f"{where} {reason}"))
                continue
            tab = joined[0].difference(link.polygon).difference(frame)
            out[link.name].append((bridge, tab, where))
    return out


def links_held(
    design: Design, linkage: FlatLinkage, bridges: tuple[Polygon, ...], rigid_removed: BaseGeometry, sheet: Polygon,
    widths_of: Callable[[Sequence[BaseGeometry]], Sequence[float]], web_mm: float,
) -> list[tuple[str, int, list[str]]]:
    """For each link: how many of its bridges join it to the frame with at least ``web_mm`` of
    material across the moat (``widths_of`` measures tabs' narrowest widths, mm: all the tabs
    in one call, which measures them together), and what is wrong with the others."""
    tabs = bridge_tabs(design, linkage, bridges, rigid_removed, sheet)
    measured = [tab for link in linkage.links for _, tab, _ in tabs[link.name] if tab is not None and tab.area > 1e-9]
    widths = iter(widths_of(measured) if measured else ())
    out = []
    for link in linkage.links:
        held, notes = 0, []
        for _, tab, where in tabs[link.name]:
            if tab is None:
                notes.append(where)
                continue
            width = float(next(widths)) if tab.area > 1e-9 else 0.0
            if width + 1e-6 >= web_mm:
                held += 1
            else:
                notes.append(f"{where} is {width:.2f} mm wide, {web_mm:g} mm needed")
        out.append((link.name, held, notes))
    return out
