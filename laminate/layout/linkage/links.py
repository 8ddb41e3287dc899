"""The flat linkage: the outline, the links it is split into, and the joints between them.

Both forms of the spec end here. A ``chain`` is first turned into an outline, named link points
and joint axis lines; from then on both forms take the same path: each axis line is clipped to
the outline (its chord), a gap of the joint's width is cut centred on it, and the pieces left are
the links. The link tree follows from which pieces each gap separates, from the named base.

A chain's outline is built exactly, not by uniting link rectangles: each link is the quadrilateral
between its two side lines and its two axis lines, and the outline walks the right sides forward
and the left sides back, so two links of different widths meet in a step that lies on their axis
and nothing is left to float round-off. A gap is the strip of the joint's width round its axis,
cut wherever it lies inside the outline next to the chord, and carried on past the outline so the
cut runs out cleanly on both sides, however the outline steps or slants there, never into another
part of the outline.

Joint frame convention (used everywhere downstream): ``normal`` is the in-plane unit vector
across the gap from the parent link to the child; ``axis`` is ``normal`` turned 90 degrees
clockwise, so (axis, normal, +z) is right-handed. A positive joint angle about ``axis`` lifts
the child toward +z, the top face, which is the face whose pouch (pouch 0) drives it there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import ChainJoint, Design, JointBase

Vec = tuple[float, float]

# Axes more oblique than this to an adjacent link make sliver links and gaps far wider than
# designed along the link; 20 degrees keeps the gap's length along the link under 3x its width.
MIN_AXIS_TO_LINK_DEG = 20.0
# How far outside its link an end-effector point may lie (rounding in a hand-typed point), mm.
END_EFFECTOR_TOLERANCE_MM = 1e-3
# Snap tolerances. The outline's vertices are put on this grid, mm: far below any laser's
# resolution, far above float round-off on parts under a metre.
SNAP_GRID_MM = 1e-9
# Pieces of a chord along an axis closer than this are one chord, and a point this close to a
# piece is on it, mm.
SNAP_MM = 1e-7
# Area below which a piece left by the gaps counts as float noise, not a link, mm^2.
AREA_TOLERANCE_MM2 = 1e-6
# An outline vertex this close beyond where a gap's side crosses the outline becomes that corner
# of the gap, mm: left, a micro-edge at the link's corner no laser cuts, which GEOS's buffers read
# as a neck ~200 times its size (they drop vertices within 1 % of the distance).
GAP_CORNER_SNAP_MM = 0.01


@dataclass(frozen=True)
class FlatJoint:
    """A joint in the fabrication plane (mm)."""

    name: str
    spec: JointBase
    parent: str
    child: str
    origin: Vec
    """midpoint of the chord: where the axis crosses the middle of the outline"""
    axis: Vec
    """unit vector along the axis"""
    normal: Vec
    """unit vector across the gap, parent to child"""
    chord: LineString
    """the axis clipped to the outline, running along +axis"""
    gap: Polygon
    """the gap cut in the rigid layer: the strip of ``gap_mm`` round the chord, a little past the outline"""

    @property
    def chord_length_mm(self) -> float:
        return float(self.chord.length)

    def to_local(self, point: Sequence[float]) -> Vec:
        """(s along the axis, t across it toward the child) of a plane point, mm."""
        dx, dy = point[0] - self.origin[0], point[1] - self.origin[1]
        return (dx * self.axis[0] + dy * self.axis[1], dx * self.normal[0] + dy * self.normal[1])

    def to_plane(self, s: float, t: float) -> Vec:
        """Plane point of local coordinates (s, t), mm."""
        return (
            self.origin[0] + s * self.axis[0] + t * self.normal[0],
            self.origin[1] + s * self.axis[1] + t * self.normal[1],
        )


@dataclass(frozen=True)
class FlatLink:
    name: str
    polygon: Polygon
    """the rigid piece, after the gaps are cut, mm"""
    parent_joint: str | None
    depth: int
    """number of joints between this link and the base"""


@dataclass(frozen=True)
class FlatLinkage:
    outline: Polygon
    links: tuple[FlatLink, ...]
    """in tree order: the base first, every link after its parent"""
    joints: tuple[FlatJoint, ...]
    """in tree order: every joint after the joint of its parent link"""
    base: str
    end_effector: Vec
    end_effector_link: str

    @cached_property
    def _links(self) -> dict[str, FlatLink]:
        return {link.name: link for link in self.links}

    @cached_property
    def _joints(self) -> dict[str, FlatJoint]:
        return {joint.name: joint for joint in self.joints}

    @cached_property
    def _children(self) -> dict[str, tuple[FlatJoint, ...]]:
        out: dict[str, list[FlatJoint]] = {link.name: [] for link in self.links}
        for joint in self.joints:
            out[joint.parent].append(joint)
        return {name: tuple(kids) for name, kids in out.items()}

    def link(self, name: str) -> FlatLink:
        return self._links[name]

    def joint(self, name: str) -> FlatJoint:
        return self._joints[name]

    def path_to_base(self, link: str) -> tuple[FlatJoint, ...]:
        """The joints from ``link`` down to the base, nearest first."""
        out = []
        current = self.link(link)
        while current.parent_joint is not None:
            joint = self.joint(current.parent_joint)
            out.append(joint)
            current = self.link(joint.parent)
        return tuple(out)

    def children(self, link: str) -> tuple[FlatJoint, ...]:
        return self._children[link]


# --- chain -> outline -----------------------------------------------------------------------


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
class _AxisInput:
    spec: JointBase
    loc: tuple
    through: Vec
    direction: Vec


@dataclass(frozen=True)
class _ChainLine:
    """The centre line of the chain: each link's start, end, heading and width."""

    starts: tuple[Vec, ...]
    ends: tuple[Vec, ...]
    headings: tuple[float, ...]
    widths: tuple[float, ...]
    axes: tuple[_AxisInput, ...]


def _chain_line(design: Design) -> _ChainLine:
    chain = design.linkage.chain
    assert chain is not None
    headings = [0.0]
    widths = [chain.base.width_mm]
    starts: list[Vec] = [(0.0, 0.0)]
    ends: list[Vec] = [(chain.base.length_mm, 0.0)]
    axes: list[_AxisInput] = []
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
        axes.append(_AxisInput(joint, loc, start, _unit(axis_angle)))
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


def _chain_outline(design: Design) -> tuple[Polygon, list[tuple[str, Vec]], list[_AxisInput], Vec, str]:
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


# --- outline form ---------------------------------------------------------------------------


def _outline_inputs(design: Design) -> tuple[Polygon, list[tuple[str, Vec]], list[_AxisInput]]:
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
        axes.append(_AxisInput(joint, ("linkage", "outline", "joints", index),
                               ((x0 + x1) / 2, (y0 + y1) / 2), ((x1 - x0) / length, (y1 - y0) / length)))
    return outline, [(p.name, p.at_mm) for p in spec.links], axes


# --- common path ----------------------------------------------------------------------------


def _chord(design: Design, outline: Polygon, axis: _AxisInput) -> LineString:
    """The stretch of the axis line inside the outline that holds the axis point, or the
    nearest one. An edge of the outline lying on the axis (the step between links of different
    widths) is part of it whichever side of the line round-off puts the edge: edges whose ends
    are both within :data:`SNAP_MM` of the line count, and stretches that close are one."""
    minx, miny, maxx, maxy = outline.bounds
    reach = 2.0 * math.hypot(maxx - minx, maxy - miny) + 1.0
    (px, py), (dx, dy) = axis.through, axis.direction
    line = LineString([(px - dx * reach, py - dy * reach), (px + dx * reach, py + dy * reach)])
    cut = line.intersection(outline)
    spans = []
    for g in getattr(cut, "geoms", [cut]):
        if isinstance(g, LineString) and g.length > 0:
            s = (shapely.get_coordinates(g) - (px, py)) @ np.array((dx, dy))
            spans.append((float(s.min()), float(s.max())))
    ring = shapely.get_coordinates(outline.exterior)
    rel = ring - (px, py)
    along = rel @ np.array((dx, dy))
    off = np.abs(rel @ np.array((-dy, dx)))
    on = off <= SNAP_MM
    for k in np.nonzero(on[:-1] & on[1:])[0]:
        spans.append((float(min(along[k], along[k + 1])), float(max(along[k], along[k + 1]))))
    if not spans:
        loc = axis.loc + ("axis",) if design.linkage.outline else axis.loc
        raise design.error(f"joint {axis.spec.name!r}: its axis line does not cross the outline", loc)
    merged: list[list[float]] = []
    for lo, hi in sorted(spans):
        if merged and lo <= merged[-1][1] + SNAP_MM:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    lo, hi = min(merged, key=lambda sp: 0.0 if sp[0] <= 0.0 <= sp[1] else min(abs(sp[0]), abs(sp[1])))
    return LineString([(px + dx * lo, py + dy * lo), (px + dx * hi, py + dy * hi)])


def _gap(outline: Polygon, chord: LineString, gap_mm: float) -> Polygon:
    """The strip of ``gap_mm`` round the chord: where it is inside the outline next to the chord,
    and where it is outside the outline beyond it, out to the moat."""
    (x0, y0), (x1, y1) = chord.coords[0], chord.coords[-1]
    length = chord.length
    d = np.array(((x1 - x0) / length, (y1 - y0) / length))
    start = np.array((x0, y0))
    minx, miny, maxx, maxy = outline.bounds
    reach = 2.0 * math.hypot(maxx - minx, maxy - miny) + 1.0
    strip = LineString([start - d * reach, start + d * (length + reach)]).buffer(gap_mm / 2.0, cap_style="flat")
    inside = strip.intersection(outline)
    middle = Point(chord.interpolate(0.5, normalized=True))
    parts = [g for g in getattr(inside, "geoms", [inside]) if isinstance(g, Polygon) and not g.is_empty]
    core = _corners_onto_vertices(min(parts, key=lambda g: g.distance(middle)), outline, start, d, gap_mm)
    s = (shapely.get_coordinates(core) - start) @ d
    over = gap_mm + 1.0  # past the outline far enough that the cut runs out into the moat
    ends = LineString([start + d * (s.min() - over), start + d * (s.max() + over)]).buffer(gap_mm / 2.0, cap_style="flat")
    outside = ends.difference(outline)
    # from another overlay, a piece beyond the outline meets the core only to round-off (or a
    # snapped corner away): onto its corners, or the union leaves it off and the gap stops short
    touching = [shapely.snap(g, core, GAP_CORNER_SNAP_MM) for g in getattr(outside, "geoms", [outside])
                if isinstance(g, Polygon) and g.distance(core) < SNAP_MM]
    gap = shapely.union_all([core, *touching])
    return gap if isinstance(gap, Polygon) else max(getattr(gap, "geoms", [gap]), key=lambda g: g.area)


def _corners_onto_vertices(core: Polygon, outline: Polygon, start: np.ndarray, d: np.ndarray, gap_mm: float) -> Polygon:
    """The gap inside the outline, each corner moved onto an outline vertex within
    :data:`GAP_CORNER_SNAP_MM` beyond its side: the link's corner is that vertex."""
    ring = shapely.get_coordinates(outline.exterior)[:-1]
    beyond = ring[np.abs((ring - start) @ np.array((-d[1], d[0]))) > gap_mm / 2.0 + SNAP_MM]
    if not len(beyond):
        return core
    coords = shapely.get_coordinates(core.exterior)
    dist = np.linalg.norm(coords[:, None, :] - beyond[None, :, :], axis=2)
    nearest = dist.argmin(axis=1)
    near = dist[np.arange(len(coords)), nearest] < GAP_CORNER_SNAP_MM
    if not near.any():
        return core
    coords[near] = beyond[nearest[near]]
    return Polygon(coords[:-1])


def _check_gaps_apart(design: Design, chords: list[LineString], axes: list[_AxisInput]) -> None:
    tree = shapely.STRtree(chords)
    widest = max(a.spec.gap_mm for a in axes)
    left, right = tree.query(chords, predicate="dwithin", distance=widest)
    for i, j in sorted(zip(left.tolist(), right.tolist(), strict=True)):
        if j <= i:
            continue
        clearance = chords[i].distance(chords[j])
        need = (axes[i].spec.gap_mm + axes[j].spec.gap_mm) / 2.0
        if clearance <= need:
            raise design.error(
                f"joints {axes[i].spec.name!r} and {axes[j].spec.name!r}: their gaps "
                f"{'cross' if clearance == 0 else 'touch'}, so the link between them would fall apart",
                axes[j].loc,
            )


def build_linkage(design: Design) -> FlatLinkage:
    """Split the design's outline into links and joints. Raises :class:`DesignError`."""
    if design.linkage.chain is not None:
        outline, link_points, axes, tip, tip_link = _chain_outline(design)
    else:
        outline, link_points, axes = _outline_inputs(design)
        tip, tip_link = None, None

    chords = [_chord(design, outline, axis) for axis in axes]
    _check_gaps_apart(design, chords, axes)
    gaps = [_gap(outline, chord, axis.spec.gap_mm) for chord, axis in zip(chords, axes, strict=True)]
    pieces_geom = outline.difference(shapely.union_all(gaps))
    pieces = [g for g in getattr(pieces_geom, "geoms", [pieces_geom]) if isinstance(g, Polygon) and g.area > AREA_TOLERANCE_MM2]

    names = _name_pieces(design, pieces, link_points)
    by_name = dict(zip(names, pieces, strict=True))
    links, joints = _tree(design, by_name, chords, gaps, axes)
    if tip is None or tip_link is None:  # an outline design: both None
        tip_link = links[-1].name
        tip = _far_point(by_name[tip_link], joints[-1] if joints else None)
    if design.end_effector is not None:
        tip, tip_link = design.end_effector.at_mm, design.end_effector.link
        off = by_name[tip_link].distance(Point(tip))
        if off > END_EFFECTOR_TOLERANCE_MM:
            raise design.error(
                f"end effector {tuple(tip)} mm is {off:.2f} mm outside its link {tip_link!r}; "
                "give a point on the link (its edge counts)",
                ("end_effector", "at_mm"),
            )
    return FlatLinkage(
        outline=outline,
        links=tuple(links),
        joints=tuple(joints),
        base=design.base_link,
        end_effector=(float(tip[0]), float(tip[1])),
        end_effector_link=tip_link,
    )


def _name_pieces(design: Design, pieces: list[Polygon], link_points: list[tuple[str, Vec]]) -> list[str]:
    loc = ("linkage", "outline", "links") if design.linkage.outline is not None else ("linkage", "chain")
    names: list[str | None] = [None] * len(pieces)
    tree = shapely.STRtree(pieces)
    for name, at in link_points:
        point = Point(at)
        hits = sorted(int(i) for i in tree.query(point, predicate="dwithin", distance=SNAP_MM))
        if not hits:
            raise design.error(f"link {name!r}: its point {tuple(at)} lies in no link (outside the outline or in a gap)", loc)
        if names[hits[0]] is not None:
            raise design.error(f"links {names[hits[0]]!r} and {name!r} are the same piece: no joint separates them", loc)
        names[hits[0]] = name
    for i, piece_name in enumerate(names):
        if piece_name is None:
            c = pieces[i].representative_point()
            raise design.error(
                f"the piece of the outline around ({c.x:.1f}, {c.y:.1f}) mm ({pieces[i].area:.3g} mm^2) "
                "has no link name; add a link point in it",
                loc,
            )
    return [n for n in names if n is not None]


def _tree(design: Design, by_name: dict[str, Polygon], chords: list[LineString], gaps: list[Polygon],
          axes: list[_AxisInput]) -> tuple[list[FlatLink], list[FlatJoint]]:
    piece_names = list(by_name)
    tree = shapely.STRtree([by_name[n] for n in piece_names])
    sides: list[tuple[str, str]] = []
    for chord, axis in zip(chords, axes, strict=True):
        # (a gap's corner snapped onto an outline vertex leaves its link that much farther off)
        hits = tree.query(chord, predicate="dwithin", distance=axis.spec.gap_mm / 2.0 + GAP_CORNER_SNAP_MM)
        touching = sorted(piece_names[int(i)] for i in hits)
        if len(touching) != 2:
            raise design.error(
                f"joint {axis.spec.name!r} separates {len(touching)} links ({', '.join(touching) or 'none'}); "
                "a joint axis must split the outline into exactly two links where it crosses",
                axis.loc,
            )
        sides.append((touching[0], touching[1]))

    base = design.base_link
    by_link: dict[str, list[int]] = {}
    for k, (a, b) in enumerate(sides):
        by_link.setdefault(a, []).append(k)
        by_link.setdefault(b, []).append(k)
    links = [FlatLink(base, by_name[base], None, 0)]
    depth = {base: 0}
    joints: list[FlatJoint] = []
    used: set[int] = set()
    frontier = [base]
    while frontier:
        current = frontier.pop(0)
        for k in by_link.get(current, []):
            if k in used:
                continue
            a, b = sides[k]
            child = b if a == current else a
            if child in depth:
                raise design.error(
                    f"joint {axes[k].spec.name!r} closes a loop of links; only open chains and trees are supported",
                    axes[k].loc,
                )
            used.add(k)
            joints.append(_flat_joint(axes[k].spec, current, child, chords[k], gaps[k], by_name))
            depth[child] = depth[current] + 1
            links.append(FlatLink(child, by_name[child], axes[k].spec.name, depth[child]))
            frontier.append(child)
    missing = sorted(set(by_name) - set(depth))
    if missing:
        raise design.error(f"links not connected to the base {base!r}: {', '.join(missing)}", ("linkage",))
    return links, joints


def _flat_joint(spec: JointBase, parent: str, child: str, chord: LineString, gap: Polygon,
                by_name: dict[str, Polygon]) -> FlatJoint:
    (x0, y0), (x1, y1) = chord.coords[0], chord.coords[-1]
    origin = ((x0 + x1) / 2.0, (y0 + y1) / 2.0)
    length = chord.length
    d = ((x1 - x0) / length, (y1 - y0) / length)
    normal = (-d[1], d[0])
    # the child is on the side of the chord its polygon lies (its nearest points, not its
    # centroid, which an L-shaped child may have on the parent's side)
    near = shapely.get_coordinates(by_name[child].intersection(chord.buffer(2.0 * spec.gap_mm + 1.0)))
    if not len(near):
        near = shapely.get_coordinates(by_name[child].centroid)
    side = float(np.mean((near - origin) @ np.asarray(normal)))
    if side < 0:
        normal = (-normal[0], -normal[1])
    axis = (normal[1], -normal[0])  # normal turned clockwise
    if axis[0] * (x1 - x0) + axis[1] * (y1 - y0) < 0:
        chord = LineString([(x1, y1), (x0, y0)])  # chord runs along +axis
    return FlatJoint(spec.name, spec, parent, child, origin, axis, normal, chord, gap)


def _far_point(polygon: Polygon, joint: FlatJoint | None) -> Vec:
    """The middle of the link's edge farthest from its proximal joint."""
    if joint is None:
        c = polygon.centroid
        return (c.x, c.y)
    coords = np.asarray(polygon.exterior.coords)[:-1]  # the ring repeats its first vertex last
    t = (coords[:, 0] - joint.origin[0]) * joint.normal[0] + (coords[:, 1] - joint.origin[1]) * joint.normal[1]
    far = coords[t >= t.max() - 1e-6]
    return (float(far[:, 0].mean()), float(far[:, 1].mean()))
