"""The flat linkage: the outline, the links it is split into, and the joints between them.

Both forms of the spec end here. A ``chain`` is first turned into an outline, named link points
and joint axis lines; from then on both forms take the same path: each axis line is clipped to
the outline (its chord), a gap of the joint's width is cut centred on it, and the pieces left are
the links. The link tree follows from which pieces each gap separates, from the named base.

Joint frame convention (used everywhere downstream): ``normal`` is the in-plane unit vector
across the gap from the parent link to the child; ``axis`` is ``normal`` turned 90 degrees
clockwise, so (axis, normal, +z) is right-handed. A positive joint angle about ``axis`` lifts
the child toward +z, the top face, which is the face whose pouch (pouch 0) drives it there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.spec import ChainJoint, Design, JointBase

Vec = tuple[float, float]

# Axes more oblique than this to an adjacent link make sliver links and gaps far wider than
# designed along the link; 20 degrees keeps the gap's length along the link under 3x its width.
MIN_AXIS_TO_LINK_DEG = 20.0
# How far outside its link an end-effector point may lie (rounding in a hand-typed point), mm.
END_EFFECTOR_TOLERANCE_MM = 1e-3
# Area below which an overlap of two pieces counts as float noise, mm^2.
AREA_TOLERANCE_MM2 = 1e-6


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
    """the axis clipped to the outline"""
    gap: Polygon
    """the gap cut in the rigid layer: the chord widened to ``gap_mm``, a little past the outline"""

    @property
    def chord_length_mm(self) -> float:
        return float(self.chord.length)

    def to_local(self, point: Vec) -> Vec:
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

    def link(self, name: str) -> FlatLink:
        return next(link for link in self.links if link.name == name)

    def joint(self, name: str) -> FlatJoint:
        return next(joint for joint in self.joints if joint.name == name)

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
        return tuple(joint for joint in self.joints if joint.parent == link)


# --- chain -> outline -----------------------------------------------------------------------


def _unit(angle_rad: float) -> Vec:
    return (math.cos(angle_rad), math.sin(angle_rad))


def _half_plane(point: Vec, direction: Vec, size: float, left: bool) -> Polygon:
    """The half plane left (or right) of the line through ``point`` along ``direction``."""
    px, py = point
    dx, dy = direction
    nx, ny = (-dy, dx) if left else (dy, -dx)
    a = (px - dx * size, py - dy * size)
    b = (px + dx * size, py + dy * size)
    return Polygon([a, b, (b[0] + nx * size, b[1] + ny * size), (a[0] + nx * size, a[1] + ny * size)])


@dataclass(frozen=True)
class _AxisInput:
    spec: JointBase
    loc: tuple
    through: Vec
    direction: Vec


def _chain_outline(design: Design) -> tuple[Polygon, list[tuple[str, Vec]], list[_AxisInput], Vec, str]:
    chain = design.linkage.chain
    assert chain is not None
    size = 10.0 * (chain.base.length_mm + chain.base.width_mm + sum(
        link.length_mm + (link.width_mm or 0.0) for link in chain.links
    ))
    # centre line: points p[i] where joint i sits, headings of each link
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
            between = abs(math.degrees(math.asin(abs(math.sin(axis_angle - link_heading)))))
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
        direction = _unit(heading)
        ends.append((start[0] + direction[0] * link.length_mm, start[1] + direction[1] * link.length_mm))

    names = design.link_names
    for i in range(1, len(names) - 1):  # links between two joints: their axes must not meet
        direction = _unit(headings[i])
        strip = LineString([
            (starts[i][0] - direction[0] * size, starts[i][1] - direction[1] * size),
            (ends[i][0] + direction[0] * size, ends[i][1] + direction[1] * size),
        ]).buffer(widths[i] / 2.0, cap_style="flat")
        a, b = axes[i - 1], axes[i]
        line_a = LineString([_along(a.through, a.direction, -size), _along(a.through, a.direction, size)]).intersection(strip)
        line_b = LineString([_along(b.through, b.direction, -size), _along(b.through, b.direction, size)]).intersection(strip)
        clearance = line_a.distance(line_b)
        need = (a.spec.gap_mm + b.spec.gap_mm) / 2.0
        if clearance <= need:
            raise design.error(
                f"joints {a.spec.name!r} and {b.spec.name!r}: their axes "
                f"{'cross' if clearance == 0 else 'come within ' + format(clearance, '.2f') + ' mm'} inside link "
                f"{names[i]!r} ({chain.links[i - 1].length_mm:g} mm long, {widths[i]:g} mm wide); "
                "lengthen the link or turn the axes closer to parallel",
                b.loc,
            )
    pieces: list[Polygon] = []
    for i, name in enumerate(names):
        direction = _unit(headings[i])
        extend = 3.0 * widths[i] + 10.0  # reaches an axis >= 20 deg oblique across the width
        s, e = starts[i], ends[i]
        back = 0.0 if i == 0 else extend
        forward = extend if i + 1 < len(names) else 0.0
        line = LineString([
            (s[0] - direction[0] * back, s[1] - direction[1] * back),
            (e[0] + direction[0] * forward, e[1] + direction[1] * forward),
        ])
        piece = line.buffer(widths[i] / 2.0, cap_style="flat")
        if i > 0:  # child side of the proximal axis: the side the link points to
            axis = axes[i - 1]
            piece = piece.intersection(_half_plane(axis.through, axis.direction, size, _left_is(axis.direction, direction)))
        if i + 1 < len(names):
            axis = axes[i]
            piece = piece.intersection(_half_plane(axis.through, axis.direction, size, not _left_is(axis.direction, direction)))
        if not isinstance(piece, Polygon) or piece.is_empty:
            joint_name = axes[max(i - 1, 0)].spec.name
            raise design.error(
                f"link {name!r} vanishes between the axes of its joints (axes of joint "
                f"{joint_name!r} and the next cross inside it); lengthen the link",
                ("linkage", "chain", "links", max(i - 1, 0)),
            )
        pieces.append(piece)
    _check_no_overlap(design, names, pieces)
    outline = shapely.union_all(pieces, grid_size=1e-9)  # the clipped pieces meet with float gaps
    if not isinstance(outline, Polygon):
        raise design.error("the chain's links do not join into one outline", ("linkage", "chain"))
    outline = shapely.normalize(shapely.set_precision(outline, 1e-9))
    link_points = [(name, _interior_point(piece)) for name, piece in zip(names, pieces)]
    tip_link = names[-1]
    return outline, link_points, axes, ends[-1], tip_link


def _along(point: Vec, direction: Vec, distance: float) -> Vec:
    return (point[0] + direction[0] * distance, point[1] + direction[1] * distance)


def _left_is(axis_direction: Vec, link_direction: Vec) -> bool:
    """Whether ``link_direction`` points to the left of a line along ``axis_direction``."""
    cross = axis_direction[0] * link_direction[1] - axis_direction[1] * link_direction[0]
    return cross > 0


def _interior_point(polygon: BaseGeometry) -> Vec:
    point = polygon.representative_point() if not polygon.centroid.within(polygon) else polygon.centroid
    return (float(point.x), float(point.y))


def _check_no_overlap(design: Design, names: list[str], pieces: list[Polygon]) -> None:
    tree = shapely.STRtree(pieces)
    for i, piece in enumerate(pieces):
        for j in tree.query(piece):
            j = int(j)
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
    outline = shapely.normalize(outline)
    axes = []
    for index, joint in enumerate(spec.joints):
        (x0, y0), (x1, y1) = joint.axis.from_mm, joint.axis.to_mm
        length = math.hypot(x1 - x0, y1 - y0)
        axes.append(_AxisInput(joint, ("linkage", "outline", "joints", index),
                               ((x0 + x1) / 2, (y0 + y1) / 2), ((x1 - x0) / length, (y1 - y0) / length)))
    return outline, [(p.name, p.at_mm) for p in spec.links], axes


# --- common path ----------------------------------------------------------------------------


def _chord(design: Design, outline: Polygon, axis: _AxisInput) -> LineString:
    minx, miny, maxx, maxy = outline.bounds
    reach = 2.0 * math.hypot(maxx - minx, maxy - miny) + 1.0
    (px, py), (dx, dy) = axis.through, axis.direction
    line = LineString([(px - dx * reach, py - dy * reach), (px + dx * reach, py + dy * reach)])
    cut = line.intersection(outline)
    pieces = [g for g in getattr(cut, "geoms", [cut]) if isinstance(g, LineString) and g.length > 0]
    if not pieces:
        raise design.error(f"joint {axis.spec.name!r}: its axis line does not cross the outline", axis.loc + ("axis",) if design.linkage.outline else axis.loc)
    through = Point(axis.through)
    chord = min(pieces, key=lambda g: g.distance(through))
    coords = list(chord.coords)
    return LineString([coords[0], coords[-1]])


def _gap_strip(chord: LineString, gap_mm: float) -> Polygon:
    (x0, y0), (x1, y1) = chord.coords[0], chord.coords[-1]
    length = chord.length
    dx, dy = (x1 - x0) / length, (y1 - y0) / length
    over = gap_mm + 1.0  # run past the outline so no sliver of material is left at the edge
    extended = LineString([(x0 - dx * over, y0 - dy * over), (x1 + dx * over, y1 + dy * over)])
    return extended.buffer(gap_mm / 2.0, cap_style="flat")


def build_linkage(design: Design) -> FlatLinkage:
    """Split the design's outline into links and joints. Raises :class:`DesignError`."""
    if design.linkage.chain is not None:
        outline, link_points, axes, tip, tip_link = _chain_outline(design)
    else:
        outline, link_points, axes = _outline_inputs(design)
        tip, tip_link = None, None

    chords = [_chord(design, outline, axis) for axis in axes]
    for i in range(len(chords)):
        for j in range(i + 1, len(chords)):
            clearance = chords[i].distance(chords[j])
            need = (axes[i].spec.gap_mm + axes[j].spec.gap_mm) / 2.0
            if clearance <= need:
                raise design.error(
                    f"joints {axes[i].spec.name!r} and {axes[j].spec.name!r}: their gaps "
                    f"{'cross' if clearance == 0 else 'touch'}, so the link between them would fall apart",
                    axes[j].loc,
                )
    gaps = [_gap_strip(chord, axis.spec.gap_mm) for chord, axis in zip(chords, axes)]
    pieces_geom = outline.difference(shapely.union_all(gaps))
    pieces = [g for g in getattr(pieces_geom, "geoms", [pieces_geom]) if isinstance(g, Polygon) and g.area > AREA_TOLERANCE_MM2]

    names = _name_pieces(design, pieces, link_points)
    by_name = dict(zip(names, pieces))
    links, joints = _tree(design, outline, by_name, chords, gaps, axes)
    if tip is None:
        tip_link = links[-1].name
        tip = _far_point(by_name[tip_link], joints[-1] if joints else None)
    if design.end_effector is not None:
        tip, tip_link = design.end_effector.at_mm, design.end_effector.link
        link_polygon = by_name[tip_link]
        off = link_polygon.distance(Point(tip))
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
    for name, at in link_points:
        point = Point(at)
        hits = [i for i, piece in enumerate(pieces) if piece.buffer(1e-9).contains(point)]
        if not hits:
            raise design.error(f"link {name!r}: its point {tuple(at)} lies in no link (outside the outline or in a gap)", loc)
        if names[hits[0]] is not None:
            raise design.error(f"links {names[hits[0]]!r} and {name!r} are the same piece: no joint separates them", loc)
        names[hits[0]] = name
    for i, name in enumerate(names):
        if name is None:
            c = pieces[i].representative_point()
            raise design.error(
                f"the piece of the outline around ({c.x:.1f}, {c.y:.1f}) mm has no link name; add a link point in it",
                loc,
            )
    return [n for n in names if n is not None]


def _tree(design, outline, by_name, chords, gaps, axes) -> tuple[list[FlatLink], list[FlatJoint]]:
    sides: list[tuple[str, str]] = []
    for chord, axis in zip(chords, axes):
        near = chord.buffer(axis.spec.gap_mm / 2.0 + 1e-6)
        touching = sorted(name for name, piece in by_name.items() if piece.intersects(near))
        if len(touching) != 2:
            raise design.error(
                f"joint {axis.spec.name!r} separates {len(touching)} links ({', '.join(touching) or 'none'}); "
                "a joint axis must split the outline into exactly two links where it crosses",
                axis.loc,
            )
        sides.append((touching[0], touching[1]))

    base = design.base_link
    links = [FlatLink(base, by_name[base], None, 0)]
    joints: list[FlatJoint] = []
    placed = {base}
    used: set[int] = set()
    frontier = [base]
    while frontier:
        current = frontier.pop(0)
        for k, (a, b) in enumerate(sides):
            if k in used or current not in (a, b):
                continue
            child = b if a == current else a
            if child in placed:
                raise design.error(
                    f"joint {axes[k].spec.name!r} closes a loop of links; only open chains and trees are supported",
                    axes[k].loc,
                )
            used.add(k)
            joints.append(_flat_joint(axes[k].spec, current, child, chords[k], gaps[k], by_name))
            links.append(FlatLink(child, by_name[child], axes[k].spec.name, links[[l.name for l in links].index(current)].depth + 1))
            placed.add(child)
            frontier.append(child)
    missing = sorted(set(by_name) - placed)
    if missing:
        raise design.error(f"links not connected to the base {base!r}: {', '.join(missing)}", ("linkage",))
    return links, joints


def _flat_joint(spec, parent, child, chord, gap, by_name) -> FlatJoint:
    (x0, y0), (x1, y1) = chord.coords[0], chord.coords[-1]
    origin = ((x0 + x1) / 2.0, (y0 + y1) / 2.0)
    length = chord.length
    d = ((x1 - x0) / length, (y1 - y0) / length)
    normal = (-d[1], d[0])
    toward = by_name[child].centroid
    if (toward.x - origin[0]) * normal[0] + (toward.y - origin[1]) * normal[1] < 0:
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
