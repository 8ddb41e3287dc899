"""The flat linkage: the outline, the links it is split into, and the joints between them.

Both forms of the spec end here. A ``chain`` is first turned into an outline, named link points
and joint axis lines; from then on both forms take the same path: each axis line is clipped to
the outline (its chord), a gap of the joint's width is cut centred on it, and the pieces left are
the links. The link tree follows from which pieces each gap separates, from the named base.

The two forms are made one in :mod:`~laminate.layout.linkage.inputs`, the chords and gaps in
:mod:`~laminate.layout.linkage.gaps`.

Joint frame convention (used everywhere downstream): ``normal`` is the in-plane unit vector
across the gap from the parent link to the child; ``axis`` is ``normal`` turned 90 degrees
clockwise, so (axis, normal, +z) is right-handed. A positive joint angle about ``axis`` lifts
the child toward +z, the top face, which is the face whose pouch (pouch 0) drives it there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from laminate.design.spec import Design, JointBase
from laminate.layout.base.frames import Vec
from laminate.layout.linkage.gaps import GAP_CORNER_SNAP_MM, check_gaps_apart, chord_of, gap_of
from laminate.layout.linkage.inputs import chain_outline, outline_inputs
from laminate.layout.linkage.plane import AREA_TOLERANCE_MM2, SNAP_MM, AxisInput

# How far outside its link an end-effector point may lie (rounding in a hand-typed point), mm.
END_EFFECTOR_TOLERANCE_MM = 1e-3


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


def build_linkage(design: Design) -> FlatLinkage:
    """Split the design's outline into links and joints. Raises :class:`DesignError`."""
    if design.linkage.chain is not None:
        outline, link_points, axes, tip, tip_link = chain_outline(design)
    else:
        outline, link_points, axes = outline_inputs(design)
        tip, tip_link = None, None

    chords = [chord_of(design, outline, axis) for axis in axes]
    check_gaps_apart(design, chords, axes)
    gaps = [gap_of(outline, chord, axis.spec.gap_mm) for chord, axis in zip(chords, axes, strict=True)]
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
          axes: list[AxisInput]) -> tuple[list[FlatLink], list[FlatJoint]]:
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
