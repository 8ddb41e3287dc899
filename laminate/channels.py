"""Fluidic channels: one from every pouch to its own inlet port on the base link.

Every channel runs at a fixed offset from the outline's *left wall* (the boundary walked from the
base toward the tips with the part on the right, i.e. clockwise), from a port row on the base up
to the joint whose pouch it feeds; there it leaves the wall on the parent side of the joint
region and enters the pouch from below. Offsets are one channel pitch (width + bond) apart and
are assigned so that the channel going farthest hugs the wall and each channel peels off from
the inside of the bundle; curves at different offsets of the same wall are at least the offset
difference apart, so the bond between neighbours holds along oblique axes, heading changes and
non-convex links alike. Channels cross each joint inside the TPU, over the gap, beside its pouch.

At a link with several child joints the children are taken in clockwise order; the channels of
a later child follow a wall with the earlier children's subtrees cut away just short of their
joint regions, so they pass those joints on the parent side. (They keep the offset they have at
the base all the way out, so a branch further out reserves more lane width than it strictly
needs; that is conservative, never too narrow.)

Channel widths and bonds are the design's (``channels.width_mm``, ``channels.min_bond_mm``, the
latter also the bond to the part edge); nothing is shrunk to fit: a joint or link too narrow for
its lanes, or a base too small for its ports, is a DesignError naming them and the shortfall.
The films' own limits (``Material.rules``) are checked afterwards by :mod:`laminate.rules`.

On the base each bundle ends in a staircase fan-out to a row of port pads across the base,
behind the joint the bundle crosses first: the innermost channel turns first, every channel
turns one pitch deeper than the one inside it, then runs to its pad, so no two cross. Each pad
is labelled on both pouch layers with the pouch's number and face (``3t`` / ``3b``) in thin
seven-segment strokes, marked by the pouch layer's ``mark`` process.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, MultiLineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring

from laminate.joint_layout import JointLayout, joint_half_length_mm
from laminate.linkage import FlatJoint, FlatLinkage, Vec
from laminate.spec import Design

# Straight run of a channel out of a joint region before it turns toward its wall, mm: keeps the
# turn clear of the seal band of the pouch it leaves.
RUN_OUT_MM = 1.0
# Port labels: seven-segment glyphs, mm. 2 mm tall strokes of 0.25 mm are legible by eye on TPU
# and wide enough that the mark pass draws two distinct edges (a kerf is ~0.1 mm).
LABEL_HEIGHT_MM = 2.0
LABEL_GLYPH_WIDTH_MM = 1.0
LABEL_STROKE_MM = 0.25
LABEL_SPACING_MM = 0.4
LABEL_GAP_MM = 0.5
"""clear space between a port pad and its label, mm"""
FACE_LETTERS = {"top": "t", "bottom": "b"}
_TOL = 1e-9
# Slack when checking that channels and ports keep their edge bond, mm: the outline's vertices
# sit on a 1e-9 mm grid, so directions along its edges are good to ~1e-8 over hundreds of mm.
_FIT_TOL = 1e-5


@dataclass(frozen=True)
class Channel:
    joint: str
    """the joint whose pouch this channel feeds"""
    centreline: LineString
    """from the port centre to inside the pouch, mm"""
    polygon: Polygon
    """the open channel, ``channels.width_mm`` wide"""
    port_centre: Vec
    port: Polygon
    """the port pad"""
    number: int = 0
    """the port's number, labelled beside its pad on both pouch layers (1 = first joint)"""
    offset_mm: float = 0.0
    """distance of the centre line from the wall it follows, mm"""
    labels: tuple[tuple[str, BaseGeometry], ...] = ()
    """(face, label strokes) marked beside the port pad on that face's pouch layer"""

    def label_text(self, face: str) -> str:
        return f"{self.number}{FACE_LETTERS[face]}"


@dataclass(frozen=True)
class _Fan:
    """A root joint's fan-out frame on the base: ``u`` along the wall away from the root, ``v`` inward."""

    root: str
    origin: Vec
    u: Vec
    v: Vec
    feeds: tuple[str, ...]
    """the joints fed through this root, innermost lane last"""
    turn_u: dict[str, float]
    port_v: dict[str, float]
    row_u: float

    def point(self, u: float, v: float) -> Vec:
        return (
            self.origin[0] + u * self.u[0] + v * self.v[0],
            self.origin[1] + u * self.u[1] + v * self.v[1],
        )


@dataclass(frozen=True)
class LanePlan:
    """Where every channel runs, fixed before the pouches are placed."""

    offsets: dict[str, float]
    """joint -> offset of its channel's centre line from its wall, mm"""
    curves: dict[str, LineString]
    """joint -> its channel's centre line along the wall, untrimmed, mm"""
    passing: dict[str, tuple[str, ...]]
    """joint -> the joints whose channels cross it, wall side first"""
    bands: dict[str, BaseGeometry]
    """joint -> the region its passing channels and their bond take near it, mm"""
    lane_s: dict[str, tuple[float, ...]]
    """joint -> axis coordinates where the passing channels cross its axis, mm"""
    fans: dict[str, _Fan]
    """root joint -> its fan-out on the base"""
    root_of: dict[str, str]
    """joint -> the root joint its channel leaves the base through"""


# --- topology -------------------------------------------------------------------------------


def _cw_ring(polygon: Polygon) -> LineString:
    """The exterior walked clockwise (the part on the right), as a line."""
    return LineString(shapely.geometry.polygon.orient(polygon, -1.0).exterior.coords)


def _left_end(joint: FlatJoint) -> Vec:
    x, y = joint.chord.coords[0]  # chords run along +axis, so the first end has the lowest s
    return (float(x), float(y))


def lane_orders(linkage: FlatLinkage) -> dict[str, list[str]]:
    """For each joint, the joints whose channels pass through it, wall side first."""
    children = _ordered_children(linkage)
    orders: dict[str, list[str]] = {}
    for joint in reversed(linkage.joints):  # children before parents
        order: list[str] = []
        for child in children[joint.child]:
            order += orders[child] + [child]
        orders[joint.name] = order
    return orders


def _ordered_children(linkage: FlatLinkage) -> dict[str, list[str]]:
    """Each link's child joints in the order the left wall meets them (clockwise)."""
    ring = _cw_ring(linkage.outline)
    length = ring.length
    pos = {j.name: ring.project(Point(_left_end(j))) for j in linkage.joints}
    out: dict[str, list[str]] = {}
    for link in linkage.links:
        kids = [j.name for j in linkage.children(link.name)]
        start = pos[link.parent_joint] if link.parent_joint is not None else 0.0
        out[link.name] = sorted(kids, key=lambda k: ((pos[k] - start) % length, k))
    return out


def _path(linkage: FlatLinkage, joint: str) -> list[str]:
    """Joints from the base out to ``joint``, root first."""
    return [j.name for j in reversed(linkage.path_to_base(linkage.joint(joint).child))]


# --- walls ----------------------------------------------------------------------------------


def _side_branch_cut(design: Design, joint: FlatJoint) -> Polygon:
    """What to cut from the wall so channels pass ``joint`` on its parent side, clear of its own
    channel's run out of its pouch."""
    w, b = design.channels.width_mm, design.channels.min_bond_mm
    half = joint_half_length_mm(design, joint.spec)
    t_cut = -(half + RUN_OUT_MM + w / 2.0 + b)
    c = joint.chord_length_mm / 2.0
    pts = [joint.to_plane(s, t) for s, t in ((-c - 1, t_cut), (c + 1, t_cut), (c + 1, half + 1), (-c - 1, half + 1))]
    return Polygon(pts)


def _wall(design: Design, linkage: FlatLinkage, cuts: frozenset[str], cache: dict) -> Polygon:
    if cuts in cache:
        return cache[cuts]
    outline = linkage.outline
    if cuts:
        rest = outline.difference(shapely.union_all([_side_branch_cut(design, linkage.joint(q)) for q in sorted(cuts)]))
        base_point = Point(linkage.link(linkage.base).polygon.representative_point())
        parts = [g for g in getattr(rest, "geoms", [rest]) if isinstance(g, Polygon)]
        wall = min(parts, key=lambda g: g.distance(base_point)) if parts else outline
    else:
        wall = outline
    cache[cuts] = wall
    return wall


def _side_branches(linkage: FlatLinkage, children: dict[str, list[str]], path: list[str]) -> frozenset[str]:
    """Joints hanging off the links of ``path`` that the left wall meets before the path's next joint."""
    cuts: set[str] = set()
    for index in range(len(path) - 1):
        link = linkage.joint(path[index]).child
        kids = children[link]
        cuts.update(kids[: kids.index(path[index + 1])])
    return frozenset(cuts)


# --- the plan -------------------------------------------------------------------------------


def plan_lanes(design: Design, linkage: FlatLinkage) -> LanePlan:
    """Offsets, wall-following centre lines and per-joint bands of every channel."""
    ch = design.channels
    w, b = ch.width_mm, ch.min_bond_mm
    pitch, edge = w + b, b
    children = _ordered_children(linkage)
    orders = lane_orders(linkage)
    roots = children[linkage.base]
    offsets: dict[str, float] = {}
    root_of: dict[str, str] = {}
    for root in roots:
        for index, name in enumerate(orders[root] + [root]):
            offsets[name] = edge + w / 2.0 + index * pitch
            root_of[name] = root

    fans = {root: _fan(design, linkage, root, orders[root] + [root]) for root in roots}

    outline_ring = _cw_ring(linkage.outline)
    walls: dict = {}
    rings: dict[int, tuple[LineString, float]] = {}
    curves: dict[str, LineString] = {}
    for joint in linkage.joints:
        path = _path(linkage, joint.name)
        wall = _wall(design, linkage, _side_branches(linkage, children, path), walls)
        if id(wall) not in rings:
            ring = _cw_ring(wall)
            rings[id(wall)] = (LineString(list(ring.coords) + list(ring.coords)[1:]), ring.length)
        doubled, length = rings[id(wall)]
        fan = fans[root_of[joint.name]]
        start = doubled.project(Point(fan.point(fan.row_u + RUN_OUT_MM, 0.0)))
        if start >= length:
            start -= length
        end = doubled.project(Point(_left_end(joint)))
        if end >= length:
            end -= length
        if end < start:
            end += length
        # past the joint's left end far enough that the curve crosses the line it leaves the
        # wall on: an oblique axis moves that crossing along the wall by offset x cot(angle)
        back = _wall_before(_cw_ring(wall) if wall is not linkage.outline else outline_ring, _left_end(joint))
        cos = abs(back[0] * joint.axis[0] + back[1] * joint.axis[1])
        sin = max(abs(back[0] * joint.axis[1] - back[1] * joint.axis[0]), 1e-3)
        reach = joint_half_length_mm(design, joint.spec) + pitch + offsets[joint.name] * cos / sin
        end = min(end + reach, start + length)
        walk = substring(doubled, start, end)
        curves[joint.name] = _offset(walk, offsets[joint.name])

    passing = {name: tuple(order) for name, order in orders.items()}
    bands: dict[str, BaseGeometry] = {}
    lane_s: dict[str, tuple[float, ...]] = {}
    ring_doubled = LineString(list(outline_ring.coords) + list(outline_ring.coords)[1:])
    ring_length = outline_ring.length
    for joint in linkage.joints:
        feeds = passing[joint.name]
        if not feeds:
            continue
        depth = max(offsets[f] for f in feeds) + w / 2.0 + b
        half = joint_half_length_mm(design, joint.spec)
        at = ring_doubled.project(Point(_left_end(joint)))
        if at < ring_length:
            at += ring_length  # middle copy, so the piece can reach back
        reach = 2.0 * (half + depth) + 2.0
        piece = substring(ring_doubled, max(at - reach, 0.0), min(at + reach, 2 * ring_length))
        bands[joint.name] = piece.buffer(depth, join_style="mitre", cap_style="flat")
        axis_line = LineString([joint.to_plane(-joint.chord_length_mm, 0.0), joint.to_plane(joint.chord_length_mm, 0.0)])
        crossings = []
        for f in feeds:
            hit = curves[f].intersection(axis_line)
            points = [g for g in getattr(hit, "geoms", [hit]) if isinstance(g, Point)]
            if points:
                crossings.append(min(joint.to_local((p.x, p.y))[0] for p in points))
        lane_s[joint.name] = tuple(sorted(crossings))
    return LanePlan(offsets, curves, passing, bands, lane_s, fans, root_of)


def _offset(walk: LineString, distance: float) -> LineString:
    """The curve ``distance`` to the right of ``walk`` (into the part), one piece."""
    curve = shapely.offset_curve(walk, -distance, join_style="mitre", mitre_limit=10.0)
    if isinstance(curve, MultiLineString):
        merged = shapely.line_merge(curve)
        curve = merged if isinstance(merged, LineString) else max(merged.geoms, key=lambda g: g.length)
    return curve


def _fan(design: Design, linkage: FlatLinkage, root: str, feeds: list[str]) -> _Fan:
    """Turn lines and the port row of the bundle leaving the base through ``root``."""
    ch = design.channels
    w, b = ch.width_mm, ch.min_bond_mm
    pitch, edge = w + b, b
    r = port_radius_mm(design)
    port_pitch = max(2 * r + b, pitch)
    joint = linkage.joint(root)
    origin = _left_end(joint)
    du = _wall_before(_cw_ring(linkage.outline), origin)
    u = (float(du[0]), float(du[1]))
    v = (-u[1], u[0])  # walking back along the wall the part is on the left
    n = len(feeds)
    port_v = {name: edge + r + k * port_pitch for k, name in enumerate(feeds)}
    reach_v = port_v[feeds[-1]] + r + b
    # the root's pouch, sensor and the run out of its pouch, within the fan's width
    half = joint_half_length_mm(design, joint.spec)
    c = joint.chord_length_mm / 2.0
    root_stuff = Polygon([joint.to_plane(s, t) for s, t in (
        (-c - 1, -(half + RUN_OUT_MM + w / 2.0)), (c + 1, -(half + RUN_OUT_MM + w / 2.0)), (c + 1, half), (-c - 1, half)
    )]).intersection(linkage.outline)
    frame = Polygon([_pt(origin, u, v, uu, vv) for uu, vv in ((-1e4, -1.0), (1e4, -1.0), (1e4, reach_v), (-1e4, reach_v))])
    near = root_stuff.intersection(frame)
    u_root = 0.0
    if not near.is_empty:
        coords = np.asarray(shapely.get_coordinates(near))
        u_root = float(np.max((coords[:, 0] - origin[0]) * u[0] + (coords[:, 1] - origin[1]) * u[1]))
    first = u_root + b + w / 2.0
    turn_u = {name: first + (n - 1 - k) * pitch for k, name in enumerate(feeds)}
    row_u = turn_u[feeds[0]] + w / 2.0 + b + r
    fan = _Fan(root, origin, u, v, tuple(feeds), turn_u, port_v, row_u)
    _check_ports_fit(design, linkage, fan, r)
    return fan


def _wall_before(ring: LineString, point: Vec) -> np.ndarray:
    """Unit vector from ``point`` back along the clockwise ``ring`` (toward the base's far end),
    taken from the whole edge it lies on, so it is as exact as the outline's vertices."""
    coords = shapely.get_coordinates(ring)
    steps = np.linalg.norm(np.diff(coords, axis=0), axis=1)
    at = ring.project(Point(point))
    index = int(np.searchsorted(np.cumsum(steps), at - 1e-6))
    start = coords[index]
    if np.linalg.norm(start - np.asarray(point)) < 1e-6:
        start = coords[index - 1]
    direction = start - np.asarray(point)
    return direction / np.linalg.norm(direction)


def _pt(origin: Vec, u: Vec, v: Vec, uu: float, vv: float) -> Vec:
    return (origin[0] + uu * u[0] + vv * v[0], origin[1] + uu * u[1] + vv * v[1])


def port_radius_mm(design: Design) -> float:
    """Radius of a port pad: the tube plus the pad margin, mm."""
    return design.ports.tube_od_mm / 2.0 + design.ports.pad_margin_mm


def label_length_mm(text: str) -> float:
    return len(text) * LABEL_GLYPH_WIDTH_MM + (len(text) - 1) * LABEL_SPACING_MM


def _check_ports_fit(design: Design, linkage: FlatLinkage, fan: _Fan, r: float) -> None:
    """Raise, naming the base link and root joint, when the fan-out and port row leave the base."""
    edge = design.channels.min_bond_mm
    w = design.channels.width_mm
    longest = max(label_length_mm(f"{len(linkage.joints)}{letter}") for letter in FACE_LETTERS.values())
    near_u = fan.turn_u[fan.feeds[-1]] - w / 2.0
    deepest = fan.row_u + r + LABEL_GAP_MM + longest
    widest = fan.port_v[fan.feeds[-1]] + r
    needed = Polygon([fan.point(uu, vv) for uu, vv in ((near_u, edge), (deepest, edge), (deepest, widest), (near_u, widest))])
    inner = linkage.link(linkage.base).polygon.buffer(-edge + _FIT_TOL, join_style="mitre")
    if inner.covers(needed):
        return

    def extent(strip: tuple[float, float, float, float], along: Vec) -> float:
        u0, v0, u1, v1 = strip
        box = Polygon([fan.point(u0, v0), fan.point(u1, v0), fan.point(u1, v1), fan.point(u0, v1)])
        coords = np.asarray(shapely.get_coordinates(inner.intersection(box)))
        if not len(coords):
            return 0.0
        return float(np.max((coords[:, 0] - fan.origin[0]) * along[0] + (coords[:, 1] - fan.origin[1]) * along[1]))

    short_u = max(0.0, deepest - extent((near_u, edge, 1e4, widest), fan.u))
    short_v = max(0.0, widest - extent((near_u, edge, deepest, 1e4), fan.v))
    n = len(fan.feeds)
    raise design.error(
        f"base link {linkage.base!r} has no room for the {n} channel(s) leaving through joint "
        f"{fan.root!r}: the fan-out, the row of {n} port pad(s) ({2 * r:.2f} mm) and their labels "
        f"need {deepest:.2f} mm behind the joint and {widest + edge:.2f} mm across from its left edge; "
        f"{short_u:.2f} mm of length and {short_v:.2f} mm of width missing",
        ("linkage",),
    )


# --- routing --------------------------------------------------------------------------------


def route_channels(
    design: Design, linkage: FlatLinkage, layouts: dict[str, JointLayout], plan: LanePlan | None = None
) -> tuple[Channel, ...]:
    """Route one channel per pouch (the same on both faces), in joint order."""
    if plan is None:
        plan = plan_lanes(design, linkage)
    w = design.channels.width_mm
    edge = design.channels.min_bond_mm
    r = port_radius_mm(design)
    channels = []
    for number, joint in enumerate(linkage.joints, start=1):
        name = joint.name
        layout = layouts[name]
        fan = plan.fans[plan.root_of[name]]
        d = plan.offsets[name]
        curve = plan.curves[name]
        pv, tu = fan.port_v[name], fan.turn_u[name]
        turn = LineString([fan.point(tu, d - w), fan.point(tu, d + w)])
        a = _first_crossing(curve, turn, 0.0)
        t_exit = -(layout.half_length_mm + RUN_OUT_MM)
        c = joint.chord_length_mm
        exit_line = LineString([joint.to_plane(-c, t_exit), joint.to_plane(c, t_exit)])
        z = _first_crossing(curve, exit_line, a)
        if a is None or z is None or z <= a:
            raise design.error(
                f"the channel of joint {name!r} cannot follow the wall of the outline from the base to "
                f"link {joint.parent!r}: the outline turns back on itself within {d:.2f} mm of its edge",
                design.joint_field(name),
            )
        along = list(substring(curve, a, z).coords)
        s_in = min(joint.to_local(p)[0] for p in layout.pouch_interior.exterior.coords) + w / 2.0
        points = [fan.point(fan.row_u, pv), fan.point(tu, pv)] + along + [
            joint.to_plane(s_in, t_exit),
            joint.to_plane(s_in, -joint.spec.pouch.length_mm / 2.0 + w / 2.0),
        ]
        line = LineString(_dedupe(points))
        polygon = line.buffer(w / 2.0, cap_style="flat", join_style="mitre")
        centre = fan.point(fan.row_u, pv)
        pad = Point(centre).buffer(r, quad_segs=16)
        labels = tuple(
            (face, _label(f"{number}{letter}", fan, fan.row_u + r + LABEL_GAP_MM, pv))
            for face, letter in FACE_LETTERS.items()
        )
        channels.append(Channel(name, line, polygon, centre, pad, number, d, labels))
    _check_inside(design, linkage, channels, edge)
    return tuple(channels)


def _first_crossing(curve: LineString, line: LineString, after: float | None) -> float | None:
    """Distance along ``curve`` of its first crossing with ``line`` beyond ``after``."""
    if after is None:
        return None
    hit = curve.intersection(line)
    points = [g for g in getattr(hit, "geoms", [hit]) if isinstance(g, Point)]
    if not points:
        return None
    along = sorted(curve.project(p) for p in points)
    beyond = [x for x in along if x > after + _TOL]
    return beyond[0] if beyond else None


def _check_inside(design: Design, linkage: FlatLinkage, channels: list[Channel], edge: float) -> None:
    """Raise, naming the joint and link, when a channel or port leaves the outline's edge bond."""
    inner = linkage.outline.buffer(-edge + _FIT_TOL, join_style="mitre")
    shapely.prepare(inner)
    shapes = [shapely.union_all([c.polygon, c.port]) for c in channels]
    inside = shapely.covers(inner, shapes)
    for channel, shape, ok in zip(channels, shapes, inside):
        if ok:
            continue
        out = shape.difference(inner)
        clearance = float(shape.distance(linkage.outline.exterior)) if linkage.outline.covers(shape) else 0.0
        depth = edge - clearance
        spot = out.representative_point()
        link = min(linkage.links, key=lambda l: l.polygon.distance(spot)).name
        raise design.error(
            f"the channel of joint {channel.joint!r} does not fit in link {link!r}: at "
            f"({spot.x:.1f}, {spot.y:.1f}) mm it comes {depth:.2f} mm too close to the edge "
            f"(it needs {design.channels.width_mm:g} mm width and {edge:g} mm edge bond at offset "
            f"{channel.offset_mm:.2f} mm from the wall); make the link {depth:.2f} mm wider",
            design.joint_field(channel.joint),
        )


def _dedupe(points: list[Vec]) -> list[Vec]:
    out = [points[0]]
    for p in points[1:]:
        if abs(p[0] - out[-1][0]) > 1e-9 or abs(p[1] - out[-1][1]) > 1e-9:
            out.append(p)
    return out


# --- labels ---------------------------------------------------------------------------------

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


def _label(text: str, fan: _Fan, u0: float, v_mid: float) -> BaseGeometry:
    """The label strokes from depth ``u0`` on, centred across the pad at ``v_mid``, reading along
    the fan's ``u`` or against it, whichever runs left to right (or upward) on the sheet."""
    length = label_length_mm(text)
    forward = fan.u[0] > 1e-9 or (abs(fan.u[0]) <= 1e-9 and fan.u[1] > 0)
    direction = fan.u if forward else (-fan.u[0], -fan.u[1])
    up = (-direction[1], direction[0])
    start_u = u0 if forward else u0 + length
    base = fan.point(start_u, v_mid)
    base = (base[0] - up[0] * LABEL_HEIGHT_MM / 2.0, base[1] - up[1] * LABEL_HEIGHT_MM / 2.0)
    matrix = [direction[0], up[0], direction[1], up[1], base[0], base[1]]
    return affinity.affine_transform(glyphs(text), matrix)

