"""Inlet ports on the port link: where the channels fan out to their row of pads.

Every channel starts at the port link (the base) and runs along the outline's wall to the
joints beyond it (see :mod:`laminate.lanes`). The ports sit together on the first straight edge
of the port link, walking back round the outline from its first joint, that holds them whole,
clear of every joint region: the channels run along the edge at their lane offsets, the
innermost turns first and every channel one pitch further back than the one inside it, each
turns inward to its own pad, and the pads stand in a row across the edge with their labels
behind them. Everything is measured in the edge's frame (``u`` along the edge away from the
joint, ``v`` inward), so the fan is straight however the rest of the wall runs.

Ports that fit on no edge are a DesignError naming the link, the joint, the edge behind the
joint and the length along it and width across it that are missing there.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.joint_regions import JointRegions, RouteFrame, full_height_intervals
from laminate.linkage import Vec
from laminate.spec import Design
from laminate.walls import cw_ring

# Port labels: seven-segment glyphs, mm. 2 mm tall strokes of 0.25 mm are legible by eye on TPU
# and wide enough that the mark pass draws two distinct edges (a kerf is ~0.1 mm).
LABEL_HEIGHT_MM = 2.0
LABEL_GLYPH_WIDTH_MM = 1.0
LABEL_STROKE_MM = 0.25
LABEL_SPACING_MM = 0.4
LABEL_GAP_MM = 0.5
"""clear space between a port pad and its label, mm"""
# Labels of neighbouring pads are kept this far apart across the row, mm.
LABEL_CLEARANCE_MM = 0.5
FACE_LETTERS = {"top": "t", "bottom": "b"}
# Edges within this angle are one straight edge, radians (the outline's vertices sit on a
# 1e-9 mm grid, so a straight edge split at a vertex turns by far less).
STRAIGHT_RAD = 1e-7
# Slack when testing that the fan lies inside the link's edge bond, mm.
FIT_TOL_MM = 1e-6


@dataclass(frozen=True)
class Fan:
    """A root joint's row of ports on one straight edge of the port link."""

    root: str
    link: str
    origin: Vec
    """the edge's end nearer the root"""
    u: Vec
    """along the edge, away from the root"""
    v: Vec
    """across it, into the link"""
    channels: tuple[str, ...]
    """the joints fed through this root, wall side first"""
    turn_u: dict[str, float]
    port_v: dict[str, float]
    row_u: float
    lane_v: dict[str, float]
    """each channel's offset from the wall along the edge, mm"""
    footprint: Polygon
    pad_radius_mm: float

    def point(self, u: float, v: float) -> Vec:
        return (
            self.origin[0] + u * self.u[0] + v * self.v[0],
            self.origin[1] + u * self.u[1] + v * self.v[1],
        )

    @property
    def start(self) -> Vec:
        """A wall point just beyond the outermost turn, where the bundle's wall walk begins."""
        first = self.channels[0]
        return self.point(self.turn_u[first] + 1.0, 0.0)


def port_radius_mm(design: Design) -> float:
    """Radius of a port pad: the tube plus the pad margin, mm."""
    return design.ports.tube_od_mm / 2.0 + design.ports.pad_margin_mm


def label_length_mm(text: str) -> float:
    return len(text) * LABEL_GLYPH_WIDTH_MM + (len(text) - 1) * LABEL_SPACING_MM


def port_pitch_mm(design: Design) -> float:
    """Centre distance of neighbouring pads across the row, mm."""
    ch = design.channels
    r = port_radius_mm(design)
    return max(2 * r + ch.min_bond_mm, ch.width_mm + ch.min_bond_mm, LABEL_HEIGHT_MM + LABEL_CLEARANCE_MM)


def _straight_edges_back(ring: LineString, start: Vec, stop: float) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The straight edges met walking back (counter-clockwise) along the clockwise ``ring`` from
    ``start``, for at most ``stop`` mm: (near end, far end, convex turn at the near end in
    radians, 0 when the wall turns the other way there) of each, collinear edges merged."""
    coords = shapely.get_coordinates(ring)[:-1]
    n = len(coords)
    at = ring.project(Point(start))
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(np.vstack([coords, coords[:1]]), axis=0), axis=1))])
    index = int(np.searchsorted(cum, at, side="right")) - 1  # edge index..index+1 holds start
    ahead = coords[(index + 1) % n]
    if np.linalg.norm(ahead - np.asarray(start)) < 1e-9:
        ahead = coords[(index + 2) % n]
    points = [ahead, np.asarray(start, dtype=float)]
    walked = 0.0
    k = index
    while walked < stop and len(points) <= n + 2:
        vertex = coords[k % n]
        if np.linalg.norm(vertex - points[-1]) > 1e-9:
            walked += float(np.linalg.norm(vertex - points[-1]))
            points.append(vertex)
        k -= 1
    edges: list[list] = []
    for a, b in zip(points[1:], points[2:]):
        if edges:
            pa, pb, _ = edges[-1]
            d0 = (pb - pa) / np.linalg.norm(pb - pa)
            d1 = (b - a) / np.linalg.norm(b - a)
            if abs(d0[0] * d1[1] - d0[1] * d1[0]) < STRAIGHT_RAD and d0 @ d1 > 0:
                edges[-1][1] = b
                continue
        edges.append([a, b, 0.0])
    # the turn at each edge's near end, walking clockwise (toward the root)
    for i, edge in enumerate(edges):
        a, b = edge[0], edge[1]
        after = points[0] if i == 0 else edges[i - 1][0]
        d_in = (a - b) / np.linalg.norm(a - b)
        d_out = (after - a) / np.linalg.norm(after - a)
        cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
        angle = float(np.arctan2(abs(cross), float(d_in @ d_out)))
        edge[2] = angle if cross < 0 else 0.0  # a right turn of a clockwise wall is convex
    return [(a, b, phi) for a, b, phi in edges]


@dataclass(frozen=True)
class _FanSize:
    turn_u: dict[str, float]
    port_v: dict[str, float]
    lane_v: dict[str, float]
    row_u: float
    end_u: float
    top_v: float


def _fan_size(design: Design, channels: tuple[str, ...], u_start: float, n_labels: int) -> _FanSize:
    ch = design.channels
    w, b = ch.width_mm, ch.min_bond_mm
    pitch, edge = w + b, b
    r = port_radius_mm(design)
    pp = port_pitch_mm(design)
    m = len(channels)
    lane_v = {name: edge + w / 2.0 + k * pitch for k, name in enumerate(channels)}
    port_v = {name: edge + r + k * pp for k, name in enumerate(channels)}
    first = u_start + b + w / 2.0
    turn_u = {name: first + (m - 1 - k) * pitch for k, name in enumerate(channels)}
    row_u = turn_u[channels[0]] + w / 2.0 + b + r
    longest = max(label_length_mm(f"{n_labels}{letter}") for letter in FACE_LETTERS.values())
    end_u = row_u + r + LABEL_GAP_MM + longest
    top_v = port_v[channels[-1]] + max(r, LABEL_HEIGHT_MM / 2.0)
    return _FanSize(turn_u, port_v, lane_v, row_u, end_u, top_v)


def place_fan(
    regions: JointRegions, root: str, channels: tuple[str, ...], keep_out: BaseGeometry, stop_mm: float,
    extra_mm: float = 0.0,
) -> Fan:
    """The ports of ``channels`` (wall side first), on the first edge behind joint ``root`` that
    holds them. ``keep_out`` is what the fan must stay clear of (the joint regions); the walk
    back along the wall goes at most ``stop_mm``. Raises DesignError when no straight edge
    holds it. ``extra_mm`` moves the staircase that much further from the joint on every edge.
    """
    design = regions.design
    linkage = regions.linkage
    frame = regions.frame(root)
    link = regions.port_link
    edge = design.channels.min_bond_mm
    inner = linkage.link(link).polygon.buffer(-edge + FIT_TOL_MM, join_style="mitre")
    ring = cw_ring(linkage.outline)
    left_end = frame.to_plane(frame.chord_s[0], 0.0)
    candidates = _straight_edges_back(ring, left_end, stop_mm)
    first_failure = None
    for near, far, convex in candidates:
        length = float(np.linalg.norm(far - near))
        u = (far - near) / length
        v = np.array((-u[1], u[0]))  # walking back along a clockwise wall, the part is on the left
        fan = _try_edge(design, channels, link, (near, u, v, length, convex), keep_out, inner, len(linkage.joints), extra_mm)
        if isinstance(fan, Fan):
            return dataclasses.replace(fan, root=root)
        if first_failure is None:
            first_failure = (near, far, convex, fan)
    raise _no_room(regions, root, channels, frame, first_failure)


def _frame_rect(near, u, v, u0, u1, v0, v1) -> Polygon:
    return Polygon([tuple(near + u * a + v * c) for a, c in ((u0, v0), (u1, v0), (u1, v1), (u0, v1))])


def _try_edge(design, channels, link, edge, keep_out, inner, n_labels, extra_mm):
    """A Fan on this edge, or (u needed, v needed, u available, v available) when it does not fit."""
    near, u, v, length, convex = edge
    ch = design.channels
    probe = _fan_size(design, channels, 0.0, n_labels)
    # the lanes run straight along the edge only where their offset curves have left the
    # corner at its near end: d tan(turn / 2) along it for a convex turn
    deepest = max(probe.lane_v.values()) + ch.width_mm / 2.0
    u_start = deepest * math.tan(min(convex, math.radians(170.0)) / 2.0)
    band = _frame_rect(near, u, v, -1.0, length + 1.0, 0.0, probe.top_v + ch.min_bond_mm)
    blocking = keep_out.intersection(band)
    parts = sorted(
        (((pts - near) @ u).min(), ((pts - near) @ u).max())
        for g in getattr(blocking, "geoms", [blocking])
        if isinstance(g, Polygon) and g.area > 1e-9
        for pts in [shapely.get_coordinates(g)]
    )
    for lo, hi in parts:  # push the fan past every obstacle it would overlap, nearest first
        if lo < u_start + probe.end_u + 1.0:
            u_start = max(u_start, hi)
    u_start += extra_mm
    size = _fan_size(design, channels, u_start, n_labels)
    w = ch.width_mm
    low_u = min(size.turn_u.values()) - w / 2.0
    needed = _frame_rect(near, u, v, low_u, size.end_u, ch.min_bond_mm, size.top_v)
    # the bundle's wall walk starts on this edge, beyond its outermost turn
    start_u = size.turn_u[channels[0]] + 1.0
    fits = start_u <= length + FIT_TOL_MM and inner.covers(needed)
    fits = fits and not needed.intersects(keep_out)
    if fits:
        to = lambda a, c: (float(near[0] + u[0] * a + v[0] * c), float(near[1] + u[1] * a + v[1] * c))  # noqa: E731
        footprint = Polygon([to(low_u, 0.0), to(size.end_u, 0.0), to(size.end_u, size.top_v + ch.min_bond_mm), to(low_u, size.top_v + ch.min_bond_mm)])
        return Fan(channels[0], link, (float(near[0]), float(near[1])), (float(u[0]), float(u[1])), (float(v[0]), float(v[1])),
                   channels, size.turn_u, size.port_v, size.row_u, size.lane_v, footprint, port_radius_mm(design))
    # what this edge offers: length along it, and width across it over the fan's length
    frame = _EdgeFrame(near, u, v)
    across = full_height_intervals(frame, inner, ch.min_bond_mm, 1e4, max(low_u, 0.0), min(size.end_u, length - ch.min_bond_mm - 1e-3))
    top = across[0][1] if across and across[0][0] <= ch.min_bond_mm + 1e-6 else ch.min_bond_mm
    return (max(size.end_u + ch.min_bond_mm, start_u), size.top_v, length, min(top, 1e4))


@dataclass(frozen=True)
class _EdgeFrame:
    """An edge's (u, v) frame with the interface of a RouteFrame (``s`` = v across, ``t`` = u)."""

    near: np.ndarray
    u: np.ndarray
    v: np.ndarray

    def to_plane(self, s: float, t: float) -> Vec:
        p = self.near + self.v * s + self.u * t
        return (float(p[0]), float(p[1]))

    def rect(self, s0, s1, t0, t1) -> Polygon:
        return Polygon([self.to_plane(s0, t0), self.to_plane(s1, t0), self.to_plane(s1, t1), self.to_plane(s0, t1)])

    def locals(self, coords: np.ndarray) -> np.ndarray:
        d = np.asarray(coords, dtype=float) - self.near
        return np.stack([d @ self.v, d @ self.u], axis=1)


def _no_room(regions: JointRegions, root: str, channels, frame: RouteFrame, failure):
    design = regions.design
    link = regions.port_link
    n = len(channels)
    if failure is None:
        return design.error(f"link {link!r} has no edge behind joint {root!r} for its {n} port(s)", ("linkage",))
    near, far, _, (need_u, need_v, have_u, have_v) = failure
    short_v = max(0.0, need_v - have_v)
    short_u = max(0.0, need_u - have_u)
    if short_v > 0:
        # widening the link moves its wall out by half the extra width; the joint's end of the
        # edge slides along the axis with it, which can shorten the edge
        u = (far - near) / np.linalg.norm(far - near)
        v = np.array((-u[1], u[0]))
        a = np.asarray(frame.axis)
        if abs(a @ v) > 1e-9:
            slide = -(short_v / 2.0) / float(a @ v) * float(a @ u)
            short_u += max(0.0, slide)
    return design.error(
        f"link {link!r} has no room for its {n} port pad(s): on its edge from ({near[0]:.1f}, {near[1]:.1f}) to ({far[0]:.1f}, {far[1]:.1f}) mm "
        f"behind joint {root!r}, the staircase, the pads ({2 * port_radius_mm(design):.2f} mm) and their labels "
        f"need {need_u:.2f} mm along the edge and {need_v + design.channels.min_bond_mm:.2f} mm across it; "
        f"{_up(short_u):.2f} mm of length and {_up(short_v):.2f} mm of width missing",
        ("linkage",),
    )


def _up(value: float) -> float:
    """``value`` rounded up to the 0.01 mm a message prints, so adding it is always enough."""
    return math.ceil(value * 100.0 - 1e-9) / 100.0 if value > 0 else 0.0


# --- port geometry --------------------------------------------------------------------------


def fan_path(fan: Fan, channel: str) -> list[Vec]:
    """The channel's path from its pad centre to its lane on the wall, mm."""
    pv, tu, lv = fan.port_v[channel], fan.turn_u[channel], fan.lane_v[channel]
    return [fan.point(fan.row_u, pv), fan.point(tu, pv), fan.point(tu, lv)]


def turn_line(fan: Fan, channel: str, width: float) -> LineString:
    """The line across the channel's lane where it turns toward its pad."""
    tu, lv = fan.turn_u[channel], fan.lane_v[channel]
    return LineString([fan.point(tu, lv - width), fan.point(tu, lv + width)])


def pad(design: Design, fan: Fan, channel: str) -> Polygon:
    return Point(fan.point(fan.row_u, fan.port_v[channel])).buffer(port_radius_mm(design), quad_segs=16)


# Seven-segment glyphs: a top, b upper right, c lower right, d bottom, e lower left, f upper
# left, g middle.
_SEGMENTS = {
    "0": "abcdef", "1": "bc", "2": "abdeg", "3": "abcdg", "4": "bcfg", "5": "acdfg",
    "6": "acdefg", "7": "abc", "8": "abcdefg", "9": "abcdfg", "t": "defg", "b": "cdefg",
}


def _segment(name: str, x0: float) -> Polygon:
    wd, h, s = LABEL_GLYPH_WIDTH_MM, LABEL_HEIGHT_MM, LABEL_STROKE_MM
    m = h / 2.0
    box = {
        "a": (0, h - s, wd, h), "b": (wd - s, m, wd, h), "c": (wd - s, 0, wd, m), "d": (0, 0, wd, s),
        "e": (0, 0, s, m), "f": (0, m, s, h), "g": (0, m - s / 2, wd, m + s / 2),
    }[name]
    return shapely.box(x0 + box[0], box[1], x0 + box[2], box[3])


def glyphs(text: str) -> BaseGeometry:
    """``text`` in seven-segment strokes, baseline along +x from the origin, mm."""
    parts = []
    for index, char in enumerate(text):
        x0 = index * (LABEL_GLYPH_WIDTH_MM + LABEL_SPACING_MM)
        parts.append(shapely.union_all([_segment(seg, x0) for seg in _SEGMENTS[char]]))
    return shapely.union_all(parts)


def label(text: str, fan: Fan, channel: str) -> BaseGeometry:
    """The label strokes behind the channel's pad, centred on it across the row, reading along
    the fan's ``u`` or against it, whichever runs left to right (or upward) on the sheet."""
    u0 = fan.row_u + fan.pad_radius_mm + LABEL_GAP_MM
    v_mid = fan.port_v[channel]
    length = label_length_mm(text)
    forward = fan.u[0] > 1e-9 or (abs(fan.u[0]) <= 1e-9 and fan.u[1] > 0)
    direction = fan.u if forward else (-fan.u[0], -fan.u[1])
    up = (-direction[1], direction[0])
    start_u = u0 if forward else u0 + length
    base = fan.point(start_u, v_mid)
    base = (base[0] - up[0] * LABEL_HEIGHT_MM / 2.0, base[1] - up[1] * LABEL_HEIGHT_MM / 2.0)
    matrix = [direction[0], up[0], direction[1], up[1], base[0], base[1]]
    return affinity.affine_transform(glyphs(text), matrix)
