"""The shapes of the ports laid out by :mod:`laminate.layout.lanes.ports`: each channel's path from its port
to its lane, the port itself (a flared mouth past the outline, or a round pad and the hole in
its outer ply), the tube zone under it that no adhesive layer holds, and its label.

Labels are seven-segment strokes marked on the pouch layer of their face, reading left to right
(or upward) as that face is seen: from above for the top face; from below for the bottom face,
so on the bottom layer's file, which is drawn from above, the strokes are mirrored.
"""

from __future__ import annotations

import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.design.welds import bond_weld_mm
from laminate.layout.base.frames import Vec
from laminate.layout.base.port_sizes import (
    FACE_LETTERS,
    LABEL_GAP_MM,
    LABEL_GLYPH_WIDTH_MM,
    LABEL_HEIGHT_MM,
    LABEL_SPACING_MM,
    LABEL_STROKE_MM,
    label_length_mm,
)
from laminate.layout.lanes.ports import Fan

# Segments per quarter turn of a pad's or a hole's circle.
CIRCLE_SEGMENTS = 16


def mouth_span(design: Design, fan: Fan, channel: str, face: str) -> tuple[float, float]:
    """Where a mouth's full width begins (``mouth_depth_mm`` inside the edge where the nearer of
    its walls meets it) and where it ends (``mouth_past_mm`` past the farther), along ``u``."""
    pv, pu = fan.port_v[face][channel], fan.port_u[face][channel]
    half = fan.sizes.mouth_drawn / 2.0
    walls = [LineString([fan.point(pu - 1e3, pv + s), fan.point(pu + 1e3, pv + s)]).intersection(fan.mouth_edge)
             for s in (-half, half)]
    at = [_along(fan, g) if isinstance(g, Point) else pu for g in walls]
    return (min(at) - design.ports.mouth_depth_mm, max(at) + design.ports.mouth_past_mm)


def fan_path(design: Design, fan: Fan, channel: str, face: str) -> list[Vec]:
    """The channel's centre line from its port to its lane on the wall, mm: from the far end of
    its mouth, past the outline (edge), or from its pad's centre (barb)."""
    pv, pu = fan.port_v[face][channel], fan.port_u[face][channel]
    tu, lv = fan.turn_u[channel], fan.lane_v[channel]
    if fan.mode == "side":
        return [fan.point(pu, -design.ports.mouth_past_mm), fan.point(pu, pv), fan.point(tu, pv), fan.point(tu, lv)]
    if fan.mode == "corner":
        pu = mouth_span(design, fan, channel, face)[1]
    return [fan.point(pu, pv), fan.point(tu, pv), fan.point(tu, lv)]


def turn_line(fan: Fan, channel: str, width: float) -> LineString:
    """The line across the channel's lane where it turns toward its port."""
    tu, lv = fan.turn_u[channel], fan.lane_v[channel]
    return LineString([fan.point(tu, lv - width), fan.point(tu, lv + width)])


def port_centre(fan: Fan, channel: str, face: str) -> Vec:
    """Where the tube goes: a mouth's middle on the part's edge, or a pad's centre."""
    if fan.mode == "side":
        return fan.point(fan.port_u[face][channel], 0.0)
    return fan.point(fan.port_u[face][channel], fan.port_v[face][channel])


def port_edge(fan: Fan) -> LineString:
    """The straight edge the ports stand along: the mouths' edge, or the pads' row's edge from
    the fan's origin to past its last pad."""
    if fan.mouth_edge is not None:
        return fan.mouth_edge
    far = max(max(u.values()) for u in fan.port_u.values()) + fan.sizes.pad_radius
    return LineString([fan.origin, fan.point(far, 0.0)])


def port_shape(design: Design, fan: Fan, channel: str, face: str, outline: Polygon) -> Polygon:
    """The open port: a mouth (its full width from ``mouth_depth_mm`` inside the edge to
    ``mouth_past_mm`` past the outline, then narrowing to the channel), or a round pad."""
    if fan.mode == "pads":
        return Point(port_centre(fan, channel, face)).buffer(fan.sizes.pad_radius, quad_segs=CIRCLE_SEGMENTS)
    sizes = fan.sizes
    if fan.mode == "side":
        pu, half, w = fan.port_u[face][channel], sizes.mouth_drawn / 2.0, design.channels.width_mm
        depth = design.ports.mouth_depth_mm
        corners = [
            (pu - w / 2.0, depth + sizes.flare), (pu - half, depth), (pu - half, -design.ports.mouth_past_mm),
            (pu + half, -design.ports.mouth_past_mm), (pu + half, depth), (pu + w / 2.0, depth + sizes.flare),
        ]
        return Polygon([fan.point(a, c) for a, c in corners])
    pv = fan.port_v[face][channel]
    half, w = sizes.mouth_drawn / 2.0, design.channels.width_mm
    inner_u, outer_u = mouth_span(design, fan, channel, face)  # the edge may be skewed
    corners = [
        (inner_u - sizes.flare, pv - w / 2.0), (inner_u, pv - half), (outer_u, pv - half),
        (outer_u, pv + half), (inner_u, pv + half), (inner_u - sizes.flare, pv + w / 2.0),
    ]
    return Polygon([fan.point(a, c) for a, c in corners])


def tube_zone(design: Design, fan: Fan, channel: str, face: str) -> Polygon:
    """Where the tube (or the barb's flange) lies between the port's two plies, out to its welds'
    outer edges: an edge mouth's full width (drawn width and a weld) from ``mouth_depth_mm``
    inside the edge, the tube's insertion depth, to ``mouth_past_mm`` past it; a barb pad and
    its weld. Every adhesive layer is cut away under it, so neither ply is glued to the core
    there: each drapes half the tube's circumference (what ``mouth_width`` assumes), mm."""
    weld = bond_weld_mm(design, face)
    sizes = fan.sizes
    if fan.mode == "pads":
        return Point(port_centre(fan, channel, face)).buffer(sizes.pad_radius + weld / 2.0, quad_segs=CIRCLE_SEGMENTS)
    half = sizes.mouth_drawn / 2.0 + weld / 2.0
    if fan.mode == "side":
        pu, past, depth = fan.port_u[face][channel], design.ports.mouth_past_mm, design.ports.mouth_depth_mm
        corners = [(pu - half, depth), (pu - half, -past), (pu + half, -past), (pu + half, depth)]
    else:
        pv = fan.port_v[face][channel]
        inner_u, outer_u = mouth_span(design, fan, channel, face)
        corners = [(inner_u, pv - half), (outer_u, pv - half), (outer_u, pv + half), (inner_u, pv + half)]
    return Polygon([fan.point(a, c) for a, c in corners])


def _along(fan: Fan, point: Point) -> float:
    return (point.x - fan.origin[0]) * fan.u[0] + (point.y - fan.origin[1]) * fan.u[1]


def barb_hole(fan: Fan, channel: str, face: str) -> Polygon | None:
    """The hole in the pad's outer ply a barb's stem goes through (barb style), else None."""
    if fan.mode != "pads":
        return None
    return Point(port_centre(fan, channel, face)).buffer(fan.sizes.hole_radius, quad_segs=CIRCLE_SEGMENTS)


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


def label_place(design: Design, fan: Fan, channel: str, face: str) -> tuple[float, float, bool]:
    """(u, v) of the label's start on the middle of its line, and whether it reads along ``u``
    (else along ``v``): behind a pad; inward of a corner mouth, between its line and the next
    of its face; inward of a side mouth, between its leg and the next of its face."""
    sizes = fan.sizes
    pv, pu = fan.port_v[face][channel], fan.port_u[face][channel]
    if fan.mode == "pads":
        return (pu + sizes.pad_radius + LABEL_GAP_MM, pv, True)
    if fan.mode == "side":
        return (pu + sizes.pitch / 2.0, design.ports.mouth_depth_mm + sizes.flare + LABEL_GAP_MM, False)
    nearest = min(fan.port_u[face].values())
    slant = sizes.mouth_drawn  # generous: the mouths' walls meet a skewed edge this much apart at most
    end = min(nearest, pu) - design.ports.mouth_depth_mm - sizes.flare - LABEL_GAP_MM - (slant if nearest != pu else 0.0)
    return (end - sizes.label, pv + sizes.pitch / 2.0, True)


def label(design: Design, fan: Fan, channel: str, face: str, text: str) -> BaseGeometry:
    """The label's strokes, reading along its line one way or the other, whichever runs left to
    right (or upward) as the face is seen. The bottom face is seen from below, where the sheet's
    x runs the other way: its strokes are laid out in that view and so come out mirrored on the
    sheet as drawn from above."""
    a, c, along_u = label_place(design, fan, channel, face)
    line = fan.u if along_u else fan.v
    mx = -1.0 if face == "bottom" else 1.0
    seen = (line[0] * mx, line[1])
    forward = seen[0] > 1e-9 or (abs(seen[0]) <= 1e-9 and seen[1] > 0)
    d_seen = seen if forward else (-seen[0], -seen[1])
    up_seen = (-d_seen[1], d_seen[0])
    d, up = (d_seen[0] * mx, d_seen[1]), (up_seen[0] * mx, up_seen[1])
    length = label_length_mm(text) if not forward else 0.0
    start = fan.point(a + length, c) if along_u else fan.point(a, c + length)
    base = (start[0] - up[0] * LABEL_HEIGHT_MM / 2.0, start[1] - up[1] * LABEL_HEIGHT_MM / 2.0)
    return affinity.affine_transform(glyphs(text), [d[0], up[0], d[1], up[1], base[0], base[1]])


def label_text(number: int, face: str) -> str:
    return f"{number}{FACE_LETTERS[face]}"
