"""The lane plan: which wall every channel follows, at what offset, from its port to its pouch.

Channels run from the port link outward through the link tree. At each joint the channels of
the pouches beyond it cross beside its pouch, in *lanes* on the side of its wall (the outline's
boundary walked clockwise, the part on the right); at a link with several joints further out, the
bundle for each of them peels off in turn, clockwise. A *corridor* is the stretch one bundle
travels together: it starts at the port link (one per root joint, from that root's fan of ports)
or at a link where bundles split (one per joint further out), runs through its joint, and on
through every link with a single joint further out, to a link where it splits again or ends.

In a corridor every channel keeps one offset from the corridor's wall: the k-th from the wall
is ``bond + width/2 + k pitch`` in (pitch = width + bond), so neighbours are a pitch apart and the
channel nearest the wall keeps a bond to the edge, however the wall turns, steps or slants
(offset curves of one line at different offsets are at least their difference apart). The
wall of the first bundle at a split is the outline itself. A later bundle's wall is the outline
less what the earlier bundles take there: their band along the wall (so the later bundle packs
against them) and, from just below its joint region outward, each earlier joint with all beyond
it (so the later bundle passes below it, on the near side). Offsets are planned per branch:
once a bundle peels off, those after it move back to the wall.

The pouch at each joint then takes what the lanes leave (see :mod:`laminate.layout.lanes.joint_layout`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.errors import DesignError
from laminate.design.spec import Design
from laminate.layout.base.joint_sizes import bottom_t
from laminate.layout.base.walls import band, cw_ring, inward, offsets_of, ring_walk, up_to, without_shallow_corners
from laminate.layout.lanes.joint_layout import JointLayout, lanes_band, place_pouch
from laminate.layout.lanes.port_groups import FanSearch, Run, side_at_distance
from laminate.layout.lanes.port_refusals import PortsRefused, no_room
from laminate.layout.lanes.ports import Fan, Refusal
from laminate.layout.lanes.shortfalls import LayoutError, Shortfall, too_narrow
from laminate.layout.linkage.links import FlatLinkage
from laminate.layout.regions.joint_regions import JointRegion, JointRegions, RouteFrame

# A lane within this of its straight line along the ports' edge still runs along it, mm (a
# corner of the wall turning by a hair moves its offset curve's vertex by far less).
STRAIGHT_TOL_MM = 1e-3
# Tries at laying the ports out clear of where the nested bundles turn off their edge.
FAN_ATTEMPTS = 4
# How far past a joint's region a corridor's wall runs on, so every channel crossing the joint
# crosses its whole region on the wall before the next corridor takes over, mm.
WALL_PAST_MM = 2.0


@dataclass(frozen=True)
class Corridor:
    """One bundle's stretch of wall, from its start through one or more joints."""

    start_link: str
    """the port link, or the link where this bundle splits from the others"""
    joints: tuple[str, ...]
    """the joints it crosses, near to far"""
    channels: tuple[str, ...]
    """the joints whose channels run in it, wall side first"""
    walk: LineString
    """its wall, from the start outward (the part on the right)"""
    curves: tuple[LineString, ...] = ()
    """each channel's centre line along the wall, in the order of ``channels``"""

    def offset_mm(self, channel: str, width: float, bond: float) -> float:
        """The channel's offset from the wall, mm."""
        return bond + width / 2.0 + self.channels.index(channel) * (width + bond)

    def curve(self, channel: str) -> LineString:
        return self.curves[self.channels.index(channel)]


@dataclass(frozen=True)
class LanePlan:
    """Where every channel runs and where every pouch sits."""

    regions: JointRegions
    order: dict[str, tuple[str, ...]]
    """link -> its far joints, clockwise"""
    lanes: dict[str, tuple[str, ...]]
    """joint -> the channels crossing it beside its pouch, wall side first"""
    corridors: tuple[Corridor, ...]
    legs: dict[str, tuple[int, ...]]
    """channel -> the corridors it runs in, from the port outward"""
    fans: tuple[Fan, ...]
    """the rows of ports, each on one edge of the port link, for the channels it names"""
    layouts: dict[str, JointLayout]

    @property
    def design(self) -> Design:
        return self.regions.design

    def fan_of(self, channel: str, face: str) -> Fan:
        """The row holding the port of ``channel`` on ``face``."""
        return next(fan for fan in self.fans if channel in fan.channels and face in fan.faces)

    @property
    def linkage(self) -> FlatLinkage:
        return self.regions.linkage


# --- the routing tree -----------------------------------------------------------------------


def _left_end(frame: RouteFrame) -> tuple[float, float]:
    return frame.to_plane(frame.chord_s[0], 0.0)


def far_joints(regions: JointRegions) -> dict[str, tuple[str, ...]]:
    """Each link's joints on its far side, in the order its wall meets them (clockwise from the
    joint it is entered by)."""
    ring = cw_ring(regions.linkage.outline)
    length = ring.length
    pos = {name: ring.project(Point(_left_end(region.frame))) for name, region in regions.regions.items()}
    kids: dict[str, list[str]] = {link.name: [] for link in regions.linkage.links}
    entry: dict[str, str] = {}
    for name, region in regions.regions.items():
        kids[region.frame.near].append(name)
        entry[region.frame.far] = name
    out = {}
    for link, names in kids.items():
        start = pos[entry[link]] if link in entry else 0.0
        out[link] = tuple(sorted(names, key=lambda k: ((pos[k] - start) % length, k)))
    return out


def lane_orders(regions: JointRegions, order: dict[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
    """joint -> the channels crossing it, wall side first: for each joint further out, clockwise,
    that joint's lanes and then its own channel."""
    out: dict[str, tuple[str, ...]] = {}

    def visit(joint: str) -> tuple[str, ...]:
        lanes: list[str] = []
        for kid in order[regions.frame(joint).far]:
            lanes += list(visit(kid)) + [kid]
        out[joint] = tuple(lanes)
        return out[joint]

    for root in order[regions.port_link]:
        visit(root)
    return out


# --- walls ----------------------------------------------------------------------------------


def near_cut(regions: JointRegions, joint: str) -> Polygon:
    """The joint and everything beyond it, cut off just below its region on the near side:
    what a later bundle passes below."""
    design = regions.design
    region = regions.regions[joint]
    frame = region.frame
    c0, c1 = frame.chord_s
    t_low = bottom_t(design, frame.joint.spec, region.half_length_mm)
    gap = frame.joint.spec.gap_mm
    return frame.rect(c0 - 0.5, c1 + 0.5, t_low - design.channels.min_bond_mm, gap / 2.0 + 0.5)


# --- the plan -------------------------------------------------------------------------------


def plan_lanes(regions: JointRegions) -> LanePlan:
    """Ports, corridors and pouch placements of every channel and joint: the ports in the
    fewest rows that fit, with the shortest channels (see :mod:`laminate.layout.lanes.port_groups`).
    Raises DesignError; :class:`PortsRefused` when the ports fit on no edge (what else would
    hold them is the what-if's to say: :mod:`laminate.whatif.ports`)."""
    order = far_joints(regions)
    ring = cw_ring(regions.linkage.outline)
    roots = order[regions.port_link]
    lanes = lane_orders(regions, order)
    search = FanSearch(regions, ring, fan_keep_out(regions, roots), lanes, side_at_distance(regions, roots, ring.length))
    first: DesignError | None = None
    for runs, split in search.ranked(roots):
        planned = _plan_runs(search, order, runs, split)
        if isinstance(planned, LanePlan):
            return planned
        first = first or planned
    if first is not None:
        raise first
    raise PortsRefused(regions, search.refusals)


def fan_keep_out(regions: JointRegions, roots: tuple[str, ...]) -> BaseGeometry:
    """What the ports stay clear of: every root's region, and below it what later bundles pass."""
    return shapely.union_all([regions.regions[r].region for r in roots] + [near_cut(regions, r) for r in roots])


def _plan_runs(search: FanSearch, order: dict[str, tuple[str, ...]], runs: tuple[Run, ...],
               split: bool) -> LanePlan | DesignError:
    """The plan with a row of ports per run (``split``: one per face), each moved back from its
    joints until every channel runs straight along its edge where it turns off; or why it
    cannot be."""
    regions, ring, lanes = search.regions, search.ring, search.lanes
    design = regions.design
    order = {**order, regions.port_link: tuple(r for run in runs for r in run.roots)}
    extra, short = 0.0, 0.0
    fans: tuple[Fan, ...] = ()
    for _ in range(FAN_ATTEMPTS):
        placed = [search.place(run, extra, split) for run in runs]
        refused = [p for p in placed if isinstance(p, Refusal)]
        if refused:
            return no_room(regions, refused, [])
        rows = [p[0] for p in placed if not isinstance(p, Refusal)]
        fans = tuple(f for row in rows for f in row)
        starts = [max(row, key=lambda f: _behind_mm(regions, ring, f)).start for row in rows]
        corridors, legs = _corridors(regions, order, lanes, ring, runs, starts)
        short = max(_staircase_short(design, fan, corridors, legs) for fan in fans)
        if short <= 1e-6:
            clash = _clash(design, fans, corridors, legs)
            if clash is not None:
                return clash
            layouts = _place_pouches(regions, lanes, corridors)
            return LanePlan(regions, order, lanes, tuple(corridors), legs, fans, layouts)
        extra += short
    x, y = fans[0].origin
    return design.error(
        f"link {regions.port_link!r}: its ports on the edge from ({x:.1f}, {y:.1f}) mm cannot be laid out "
        f"where the channels run straight along its wall (still {short:.2f} mm short after "
        f"{FAN_ATTEMPTS} tries); lengthen the link",
        ("linkage",),
    )


def _behind_mm(regions: JointRegions, ring: LineString, fan: Fan) -> float:
    """How far along the wall a row's start lies behind its root, mm (the channels of a run
    whose faces stand on two edges start from the farther)."""
    frame = regions.frame(fan.root)
    return (ring.project(Point(frame.to_plane(frame.chord_s[0], 0.0))) - ring.project(Point(fan.start))) % ring.length


def _clash(design: Design, fans: tuple[Fan, ...], corridors: list[Corridor],
           legs: dict[str, tuple[int, ...]]) -> DesignError | None:
    """Rows of ports on several edges must keep a channel and a bond clear of each other's
    channels and rows (the channels of one row keep clear of it by its own layout)."""
    clear = design.channels.width_mm / 2.0 + design.channels.min_bond_mm
    for fan, other in itertools.permutations(fans, 2):
        if not set(fan.faces) & set(other.faces):
            continue  # on two faces: apart in the stack
        keep = fan.footprint.buffer(clear)
        hits = [c for c in other.channels if corridors[legs[c][0]].curve(c).intersects(keep)]
        if hits or keep.intersects(other.footprint):
            x, y = other.origin
            return design.error(
                f"link {fans[0].link!r}: the ports on the edge from ({x:.1f}, {y:.1f}) mm come within a channel and a bond "
                f"of the ports of joint {fan.root!r}; lengthen or widen the link",
                ("linkage",),
            )
    return None


def _corridors(regions: JointRegions, order: dict[str, tuple[str, ...]], lanes: dict[str, tuple[str, ...]], ring: LineString,
               runs: tuple[Run, ...], starts: list[tuple[float, float]]) -> tuple[list[Corridor], dict[str, tuple[int, ...]]]:
    """Every corridor, from each run's row of ports outward, and each channel's corridors in order."""
    design = regions.design
    linkage = regions.linkage
    pitch = design.channels.width_mm + design.channels.min_bond_mm
    corridors: list[Corridor] = []
    legs: dict[str, list[int]] = {name: [] for name in lanes}

    def run_from(link: str, joint: str, walls: Polygon | None, start: tuple[float, float]) -> None:
        """The corridor of the bundle through ``joint`` out of ``link``, then what follows it."""
        path = [joint]
        while len(order[regions.frame(path[-1]).far]) == 1:
            path.append(order[regions.frame(path[-1]).far][0])
        bundle = lanes[joint] + (joint,)
        last = regions.regions[path[-1]]
        # on past the joint's region, and along any step of the outline on its axis
        past = 2.0 * last.half_length_mm + WALL_PAST_MM + len(lanes[path[-1]]) * pitch + last.frame.joint.chord_length_mm
        walk = ring_walk(ring if walls is None else cw_ring(walls), start, _left_end(last.frame), past)
        walk = without_shallow_corners(walk, len(bundle) * pitch)  # its farthest offset and its band
        offsets = [design.channels.min_bond_mm + design.channels.width_mm / 2.0 + k * pitch for k in range(len(bundle))]
        corridors.append(Corridor(link, tuple(path), bundle, walk, offsets_of(walk, offsets)))
        for name in bundle:
            legs[name].append(len(corridors) - 1)
        split = regions.frame(path[-1]).far
        if order[split]:
            depth = sum((len(lanes[kid]) + 1) * pitch for kid in order[split])
            split_at(split, _split_start(regions.regions[path[-1]], ring, depth))

    def split_at(link: str, start0: tuple[float, float], kids: tuple[str, ...] | None = None) -> None:
        """The corridors of each bundle leaving ``link`` from ``start0`` on its wall (through
        ``kids``, default all its far joints): the first along the outline, each later one
        along the earlier ones' band and below their joints."""
        into = inward(ring, start0)
        taken: list[BaseGeometry] = []
        depth = 0.0
        for kid in order[link] if kids is None else kids:
            start = (start0[0] + into[0] * depth, start0[1] + into[1] * depth)
            walls = None
            if taken:
                rest = linkage.outline.difference(shapely.union_all(taken))
                parts = [g for g in getattr(rest, "geoms", [rest]) if isinstance(g, Polygon)]
                walls = min(parts, key=lambda g: g.distance(Point(start)))
            run_from(link, kid, walls, start)
            kid_frame = regions.regions[kid].frame
            k0, k1 = kid_frame.chord_s
            to_kid = up_to(corridors[-1].walk, kid_frame.line(0.0, k0 - 1.0, k1 + 1.0))
            width = (len(lanes[kid]) + 1) * pitch
            # a later bundle's wall is the inner edge of this band and passes below this joint
            taken += [band(to_kid, width), near_cut(regions, kid)]
            depth += width

    for run, start in zip(runs, starts, strict=True):
        split_at(regions.port_link, start, run.roots)
    return corridors, {k: tuple(v) for k, v in legs.items()}


# Steps back along the wall when looking for a split point behind an oblique axis, mm, and
# how far back it may go.
SPLIT_STEP_MM = 0.5
SPLIT_REACH_MM = 300.0


def _split_start(region: JointRegion, ring: LineString, depth: float) -> tuple[float, float]:
    """Where the bundles leaving a link beyond the joint of ``region`` begin on the wall: just
    behind the joint's region, and far enough back that the deepest of them (``depth`` mm in
    from the wall) still begins behind the joint's axis (behind an oblique axis the wall's
    normal runs across it)."""
    frame = region.frame
    back = frame.to_plane(frame.chord_s[0], -(region.half_length_mm + WALL_PAST_MM))
    at = ring.project(Point(back))
    first = ring.interpolate(at)
    limit = frame.to_local((first.x, first.y))[1]
    for k in range(int(SPLIT_REACH_MM / SPLIT_STEP_MM)):
        p = ring.interpolate((at - k * SPLIT_STEP_MM) % ring.length)
        into = inward(ring, (p.x, p.y))
        if frame.to_local((p.x + into[0] * depth, p.y + into[1] * depth))[1] <= limit + 1e-9:
            return (p.x, p.y)
    return (first.x, first.y)


def _staircase_short(design: Design, fan: Fan, corridors: list[Corridor], legs: dict[str, tuple[int, ...]]) -> float:
    """How much further from the joints the ports must go, mm (0 when they need not): every
    channel must still run straight along the fan's edge where it turns off toward its pad, and
    where its lane leaves that edge (a nested bundle turning below a joint), it must keep clear
    of the staircase and the pads."""
    w, b = design.channels.width_mm, design.channels.min_bond_mm
    frame = np.stack([fan.u, fan.v], axis=1)
    origin = np.asarray(fan.origin)
    keep = fan.footprint.buffer(w / 2.0 + b)
    low_u = min(fan.turn_u.values()) - w / 2.0
    short = 0.0
    for name in fan.channels:
        curve = corridors[legs[name][0]].curve(name)
        coords = shapely.get_coordinates(curve)
        uv = (coords - origin) @ frame
        off = np.abs(uv[:, 1] - fan.lane_v[name]) > STRAIGHT_TOL_MM
        on = int(np.argmax(~off))  # where the lane reaches the fan's edge (from a farther row's edge: later)
        if off[on] or not off[on:].any():
            continue
        depart = on + int(np.argmax(off[on:])) - 1  # the last vertex still on the lane's straight line
        # straight over the whole staircase, a bond and a width short of its innermost turn ...
        short = max(short, uv[depart, 0] + w + b - low_u)
        # ... and clear of the staircase and pads wherever it goes after
        after = LineString(coords[depart:])
        if after.intersects(keep):
            inside = (shapely.get_coordinates(after.intersection(keep)) - origin) @ frame
            short = max(short, float(inside[:, 0].max()) - (low_u - w / 2.0 - b))
    return short


def _place_pouches(regions: JointRegions, lanes: dict[str, tuple[str, ...]], corridors: list[Corridor]) -> dict[str, JointLayout]:
    """Each joint's pouch beside the lanes of the corridor crossing it. Raises a LayoutError
    naming every joint whose pouch group does not fit, when any does not."""
    design = regions.design
    crossing = {}
    for corridor in corridors:
        for joint in corridor.joints:
            crossing[joint] = corridor
    layouts = {}
    short: list[Shortfall] = []
    for name, region in regions.regions.items():
        corridor = crossing[name]
        taken = lanes_band(design, region, corridor.walk, len(lanes[name]))
        layout = place_pouch(regions, name, taken)
        if not isinstance(layout, JointLayout):
            short.append(too_narrow(regions, name, layout, lanes[name]))
            continue
        layouts[name] = layout
    if short:
        raise LayoutError(tuple(short), regions)
    return layouts
