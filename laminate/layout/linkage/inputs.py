"""The two input forms turned into one: an outline, named link points and joint axis lines.

A ``chain``'s outline is built exactly, not by uniting link rectangles: each link is the
quadrilateral between its two side lines and its two axis lines, and the outline walks the right
sides forward and the left sides back, so two links of different widths meet in a step that lies
on their axis and nothing is left to float round-off. An ``outline`` is read as given, snapped to
the grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import ChainJoint, Design
from laminate.layout.base.frames import Vec
from laminate.layout.linkage.plane import AREA_TOLERANCE_MM2, SNAP_GRID_MM, AxisInput

# Axes more oblique than this to an adjacent link make sliver links and gaps far wider than
# designed along the link; 20 degrees keeps the gap's length along the link under 3x its width.
MIN_AXIS_TO_LINK_DEG = 20.0


def _unit(angle_rad: float) -> Vec:
    return (math.cos(angle_rad), math.sin(angle_rad))


def _along(point: Vec, direction: Vec, distance: float) -> Vec:
    return (point[0] + direction[0] * distance, point[1] + direction[1] * distance)


def _meet(point: Vec, direction: Vec, through: Vec, axis: Vec) -> Vec:
    """Where the line through ``point`` along ``direction`` crosses the line through ``through``
    along ``axis`` (never parallel here: axes are at least 20 degrees from their links)."""
    det = direction[0] * axis[1] - direction[1] * axis[0]
    dx, dy = through[0] - point[0], through[1] - point[1]
    lam = (dx * axis[1] - dy * axis[0]) / det
    return _along(point, direction, lam)


@dataclass(frozen=True)
class _ChainLine:
    """The centre line of the chain: each link's start, end, heading and width."""

    starts: tuple[Vec, ...]
    ends: tuple[Vec, ...]
    headings: tuple[float, ...]
    widths: tuple[float, ...]
    axes: tuple[AxisInput, ...]


def _chain_line(design: Design) -> _ChainLine:
    chain = design.linkage.chain
    assert chain is not None
    headings = [0.0]
    widths = [chain.base.width_mm]
    starts: list[Vec] = [(0.0, 0.0)]
    ends: list[Vec] = [(chain.base.length_mm, 0.0)]
    axes: list[AxisInput] = []
    for index, link in enumerate(chain.links):
        loc = ("linkage", "chain", "links", index, "joint")
        incoming = headings[-1]
        heading = incoming + math.radians(link.heading_deg)
        joint: ChainJoint = link.joint
        axis_deg = joint.axis_deg if joint.axis_deg is not None else 90.0 + link.heading_deg / 2.0
        axis_angle = incoming + math.radians(axis_deg)
        for name, link_heading in (("incoming", incoming), ("outgoing", heading)):
            between = abs(math.degrees(math.asin(min(1.0, abs(math.sin(axis_angle - link_heading))))))
            if between < MIN_AXIS_TO_LINK_DEG:
                raise design.error(
                    f"joint {joint.name!r}: axis is {between:.1f} deg from the {name} link; "
                    f"it must be at least {MIN_AXIS_TO_LINK_DEG:.0f} deg from both links",
                    loc + ("axis_deg",),
                )
        start = ends[-1]
        axes.append(AxisInput(joint, loc, start, _unit(axis_angle)))
        headings.append(heading)
        widths.append(link.width_mm or widths[-1])
        starts.append(start)
        ends.append(_along(start, _unit(heading), link.length_mm))
    return _ChainLine(tuple(starts), tuple(ends), tuple(headings), tuple(widths), tuple(axes))


def _chain_quads(design: Design, line: _ChainLine) -> list[tuple[Vec, Vec, Vec, Vec]]:
    """Each link's (back right, front right, front left, back left) corners, mm."""
    names = design.link_names
    quads = []
    for i in range(len(names)):
        d = _unit(line.headings[i])
        left = (-d[1], d[0])
        half = line.widths[i] / 2.0
        sides = []
        for sign in (-1.0, 1.0):  # right side, then left side
            on_side = _along(line.starts[i], left, sign * half)
            if i == 0:
                back = on_side
            else:
                axis = line.axes[i - 1]
                back = _meet(on_side, d, axis.through, axis.direction)
            if i + 1 < len(names):
                axis = line.axes[i]
                front = _meet(on_side, d, axis.through, axis.direction)
            else:
                front = _along(on_side, d, math.dist(line.starts[i], line.ends[i]))
            sides.append((back, front))
        (br, fr), (bl, fl) = sides
        quads.append([br, fr, fl, bl])
    # Neighbouring links' corners on their axis closer than any layer's narrowest web are one
    # corner: a step that small is no feature a laser can make, only a tip of material the
    # design rules rightly read as thinner than a web (the links taper by half of it instead).
    snap = max(design.material_of(layer).rules.min_web_mm for layer in design.layers)
    for i in range(len(quads) - 1):
        for i_front, i_back in ((1, 0), (2, 3)):
            a, b = quads[i][i_front], quads[i + 1][i_back]
            if math.dist(a, b) < snap:
                mid = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
                quads[i][i_front] = quads[i + 1][i_back] = mid
    return [(q[0], q[1], q[2], q[3]) for q in quads]


def _check_links_remain(design: Design, line: _ChainLine, quads: list[tuple[Vec, Vec, Vec, Vec]]) -> None:
    """Each link's sides must run forward from its back axis to its front axis."""
    for i, (br, fr, fl, bl) in enumerate(quads):
        d = _unit(line.headings[i])
        for back, front in ((br, fr), (bl, fl)):
            if (front[0] - back[0]) * d[0] + (front[1] - back[1]) * d[1] <= 0.0:
                joint = line.axes[max(i - 1, 0)].spec.name
                raise design.error(
                    f"link {design.link_names[i]!r} vanishes between the axes of its joints (axes of joint "
                    f"{joint!r} and the next cross inside it); lengthen the link",
                    ("linkage", "chain", "links", max(i - 1, 0)),
                )


def _check_axes_apart(design: Design, line: _ChainLine, quads: list[tuple[Vec, Vec, Vec, Vec]]) -> None:
    """Links between two joints: their axes must not meet or come within the gaps inside them."""
    names = design.link_names
    chain = design.linkage.chain
    assert chain is not None
    for i in range(1, len(names) - 1):
        br, fr, fl, bl = quads[i]
        a, b = line.axes[i - 1], line.axes[i]
        clearance = LineString([br, bl]).distance(LineString([fr, fl]))
        need = (a.spec.gap_mm + b.spec.gap_mm) / 2.0
        if clearance <= need:
            raise design.error(
                f"joints {a.spec.name!r} and {b.spec.name!r}: their axes "
                f"{'cross' if clearance == 0 else 'come within ' + format(clearance, '.2f') + ' mm'} inside link "
                f"{names[i]!r} ({chain.links[i - 1].length_mm:g} mm long, {line.widths[i]:g} mm wide); "
                "lengthen the link or turn the axes closer to parallel",
                b.loc,
            )


def chain_outline(design: Design) -> tuple[Polygon, list[tuple[str, Vec]], list[AxisInput], Vec, str]:
    line = _chain_line(design)
    quads = _chain_quads(design, line)
    _check_axes_apart(design, line, quads)
    _check_links_remain(design, line, quads)
    names = design.link_names
    pieces = [Polygon(q) for q in quads]
    _check_no_overlap(design, names, pieces)
    # right sides forward, left sides back: neighbouring corners on one axis make its step
    ring = [p for br, fr, _, _ in quads for p in (br, fr)] + [p for _, _, fl, bl in reversed(quads) for p in (fl, bl)]
    # snapped, the ring may fall apart into several pieces: BaseGeometry, checked below
    outline: BaseGeometry = shapely.normalize(shapely.set_precision(Polygon(_dedupe(ring)), SNAP_GRID_MM))
    if not isinstance(outline, Polygon) or not outline.is_valid:
        raise design.error("the chain's links do not join into one outline (it crosses itself)", ("linkage", "chain"))
    link_points = [(name, _interior_point(piece)) for name, piece in zip(names, pieces, strict=True)]
    return outline, link_points, list(line.axes), line.ends[-1], names[-1]


def _dedupe(points: list[Vec]) -> list[Vec]:
    out = [points[0]]
    for p in points[1:]:
        if math.dist(p, out[-1]) > SNAP_GRID_MM:
            out.append(p)
    if math.dist(out[0], out[-1]) <= SNAP_GRID_MM:
        out.pop()
    return out


def _interior_point(polygon: BaseGeometry) -> Vec:
    point = polygon.representative_point() if not polygon.centroid.within(polygon) else polygon.centroid
    return (float(point.x), float(point.y))


def _check_no_overlap(design: Design, names: list[str], pieces: list[Polygon]) -> None:
    tree = shapely.STRtree(pieces)
    for i, piece in enumerate(pieces):
        for index in tree.query(piece):
            j = int(index)
            if j <= i + 1:
                continue  # neighbours share exactly their joint line
            overlap = piece.intersection(pieces[j]).area
            if overlap > AREA_TOLERANCE_MM2:
                raise design.error(
                    f"links {names[i]!r} and {names[j]!r} overlap by {overlap:.2f} mm^2; "
                    "change headings or lengths so the chain does not cross itself",
                    ("linkage", "chain", "links", j - 1),
                )


def outline_inputs(design: Design) -> tuple[Polygon, list[tuple[str, Vec]], list[AxisInput]]:
    spec = design.linkage.outline
    assert spec is not None
    outline = Polygon(spec.points_mm)
    if not outline.is_valid or outline.area <= 0:
        reason = shapely.is_valid_reason(outline)
        raise design.error(f"the outline is not a simple polygon ({reason})", ("linkage", "outline", "points_mm"))
    outline = shapely.normalize(shapely.set_precision(outline, SNAP_GRID_MM))
    axes = []
    for index, joint in enumerate(spec.joints):
        (x0, y0), (x1, y1) = joint.axis.from_mm, joint.axis.to_mm
        length = math.hypot(x1 - x0, y1 - y0)
        axes.append(AxisInput(joint, ("linkage", "outline", "joints", index),
                               ((x0 + x1) / 2, (y0 + y1) / 2), ((x1 - x0) / length, (y1 - y0) / length)))
    return outline, [(p.name, p.at_mm) for p in spec.links], axes
