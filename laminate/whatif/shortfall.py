"""The what-if above the layout: for every shortfall a stage reported, what to change in the file.

The layout stages report what does not fit (:mod:`laminate.layout.lanes.shortfalls`); this module
finds, for each, changes to the design file that make it fit, by re-running the stages on
changed copies of the design and measuring the joint again exactly as the build measures it:

- a chain joint too narrow: the least widening of its near link, its far link or both (each by
  the same amount) that fits, by bisection, rounded up to the 0.01 mm the message prints; then,
  as alternatives, a pouch narrower along the axis, a narrower sensor, or no sensor, each kept
  only when it fits;
- an outline joint too narrow: the points of the outline's edges that end its span at one end
  (the far end from the channels' wall, or the other when that needs less) moved outward along
  the axis by the least that fits; then those alternatives;
- a chain link a channel leaves the edge bond of: that link wider by what is missing (more, in
  steps of it, until the rebuilt layout keeps the channel in).

The first fix of each shortfall is measured with the first fixes of the shortfalls before it
made; then the whole layout is rebuilt with all of them, and what it still finds short (a link
widened for one joint can move a corner of its neighbour's, and the routes run only once the
pouches fit) is fixed the same way, a few rounds, with a margin (:data:`ROUND_MARGIN_MM`).
What was made is the error's ``fix_all``,
and whether the rebuilt layout then fits, ``fix_all_fits``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from laminate.design.errors import DesignError, round_up
from laminate.design.spec import Design, design_from_data
from laminate.design.yamlio import FieldPath
from laminate.layout.base.joint_sizes import group_mm
from laminate.layout.base.walls import cw_ring, ring_walk
from laminate.layout.build import build_laminate
from laminate.layout.lanes.joint_layout import free_span, lanes_band
from laminate.layout.lanes.shortfalls import Fix, LayoutError, Shortfall, Value, binding_points
from laminate.layout.linkage.links import build_linkage
from laminate.layout.regions.joint_regions import JointRegions, build_regions

BISECTION_STEPS = 16
# Most widening tried, as a multiple of the shortfall along the axis (an axis 20 degrees from
# its link needs about 1/sin(20) = 2.9 times more width than axis length), plus a margin, mm.
MOST_WIDENING_FACTOR = 4.0
MOST_WIDENING_MARGIN_MM = 20.0
# Widenings tried for a channel that leaves its edge bond, in multiples of what it misses.
CHANNEL_TRIES = 3
# Times the layout is rebuilt with every fix made, to fix what it still finds short.
FIX_ROUNDS = 4
# What a fix made after a rebuild adds to the least it measured, mm: near a step between two
# links' widths the layout's measure of one joint moves by hundredths (and at times by tenths)
# as its neighbour's link widens, so fixes of the least each can undo each other in turn.
ROUND_MARGIN_MM = 0.5

Change = tuple[FieldPath, Value]


def explained(design: Design, error: LayoutError) -> LayoutError:
    """``error`` with the fixes of every shortfall, and every change at once (see the module
    docstring): the first fixes made in turn, then the layout rebuilt with them, and what it
    still finds short fixed too (a wider link can move a neighbouring joint's corner), up to
    :data:`FIX_ROUNDS` times."""
    current, made = design, dict[FieldPath, Value]()
    fixes: dict[int, tuple[Fix, ...]] = {}
    for index, shortfall in enumerate(error.shortfalls):
        fixes[index] = _fixes_of(current, shortfall)
        current = _made(current, fixes[index], made)
    fits = False
    for _ in range(FIX_ROUNDS):
        remaining = _still_short(current)
        fits = remaining is None
        if not remaining:
            break
        before = current
        for shortfall in remaining:
            found = _fixes_of(current, shortfall, ROUND_MARGIN_MM)
            at = next((i for i, s in enumerate(error.shortfalls) if (s.kind, s.joint) == (shortfall.kind, shortfall.joint)), None)
            if at is not None and found and found[0].changes:
                fixes[at] = (_merged(design, fixes[at][0] if fixes[at] else None, found[0]), *fixes[at][1:])
            current = _made(current, found, made)
        if current is before:
            break
    return error.with_fixes(fixes, tuple(made.items()), fits)


def _fixes_of(design: Design, shortfall: Shortfall, margin_mm: float = 0.0) -> tuple[Fix, ...]:
    if shortfall.kind == "joint":
        return joint_fixes(design, shortfall, margin_mm)
    return channel_fixes(design, shortfall, margin_mm)


def _made(design: Design, found: tuple[Fix, ...], made: dict[FieldPath, Value]) -> Design:
    """``design`` with the first of ``found`` made (and recorded in ``made``), if it is one."""
    if not found or not found[0].changes:
        return design
    changed = variant(design, found[0].changes)
    if changed is None:
        return design
    made.update(found[0].changes)
    return changed


def _still_short(design: Design) -> tuple[Shortfall, ...] | None:
    """The shortfalls the layout of ``design`` still has (None: it fits; (): it fails otherwise)."""
    try:
        build_laminate(design)
    except LayoutError as err:
        return err.shortfalls
    except DesignError:
        return ()
    return None


def _merged(design: Design, first: Fix | None, more: Fix) -> Fix:
    """``first`` and then ``more`` as one fix (a chain's widths said against the file's)."""
    if first is None or not first.changes:
        return more
    changes = {**dict(first.changes), **dict(more.changes)}
    widths = {path: (name, width) for name, (path, width) in _chain_width_fields(design).items()} \
        if design.linkage.chain is not None else {}
    grown = {f: v - widths[f][1] for f, v in changes.items() if f in widths and isinstance(v, float)}
    if len(grown) == len(changes):
        note = " and ".join(f"link {widths[f][0]!r} {d:.2f} mm wider" for f, d in grown.items())
    else:
        note = f"{first.note}, and {more.note}"
    return Fix(note, tuple(changes.items()))


def variant(design: Design, changes: tuple[Change, ...]) -> Design | None:
    """``design`` with each value written at its field path; None when that is no valid design."""
    data: dict[str, Any] = design.model_dump(mode="json", exclude_none=True)
    for path, value in changes:
        node: Any = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = list(value) if isinstance(value, tuple) else value
    try:
        return design_from_data(data)
    except DesignError:
        return None


def lane_band(regions: JointRegions, name: str, n_lanes: int) -> BaseGeometry | None:
    """The band the lanes of a chain joint take: as the build makes it, from the outline's wall
    (a chain's only corridor follows the outline)."""
    if not n_lanes:
        return None
    design = regions.design
    region = regions.regions[name]
    frame = region.frame
    ring = cw_ring(regions.linkage.outline)
    reach = 4.0 * (region.half_length_mm + n_lanes * (design.channels.width_mm + design.channels.min_bond_mm) + 10.0)
    left = frame.to_plane(frame.chord_s[0], 0.0)
    at = ring.project(Point(left))
    behind = ring.interpolate((at - reach) % ring.length)
    walk = ring_walk(ring, (behind.x, behind.y), left, reach)
    return lanes_band(design, region, walk, n_lanes)


def _chain_width_fields(design: Design) -> dict[str, tuple[FieldPath, float]]:
    """link -> (field path of its width, its width in effect), for a chain."""
    chain = design.linkage.chain
    assert chain is not None
    out: dict[str, tuple[FieldPath, float]] = {chain.base.name: (("linkage", "chain", "base", "width_mm"), chain.base.width_mm)}
    width = chain.base.width_mm
    for index, link in enumerate(chain.links):
        width = link.width_mm or width
        out[link.name] = (("linkage", "chain", "links", index, "width_mm"), width)
    return out


def _fits(design: Design, name: str, n_lanes: int) -> bool:
    try:
        regions = build_regions(design, build_linkage(design), only=(name,))
    except DesignError:
        return False
    span = free_span(regions.regions[name], lane_band(regions, name, n_lanes))
    return span[1] - span[0] + 1e-9 >= group_mm(design, regions.regions[name].frame.joint.spec)


def _least(trial: Callable[[float], bool], most: float) -> float | None:
    """The least amount in (0, ``most``] for which ``trial`` holds, rounded up to 0.01 mm (None:
    not even ``most``)."""
    if not trial(most):
        return None
    lo, hi = 0.0, most
    for _ in range(BISECTION_STEPS):
        mid = (lo + hi) / 2.0
        lo, hi = (lo, mid) if trial(mid) else (mid, hi)
    delta = round_up(hi)
    return delta if trial(delta) else round_up(hi + 0.01)


def chain_widening(design: Design, name: str, near: str, far: str, n_lanes: int, missing: float) -> dict[str, float] | None:
    """The least widening of ``near``, ``far`` or both (each by the same amount) that makes the
    chain joint ``name`` fit, mm per link; None when none does."""
    fields = _chain_width_fields(design)
    most = MOST_WIDENING_FACTOR * missing + MOST_WIDENING_MARGIN_MM
    best: dict[str, float] | None = None
    for names in ((near,), (far,), (near, far)):
        def trial(delta: float, names: tuple[str, ...] = names) -> bool:
            widened = variant(design, tuple((fields[n][0], fields[n][1] + delta) for n in names))
            return widened is not None and _fits(widened, name, n_lanes)

        delta = _least(trial, most)
        if delta is not None and (best is None or delta * len(names) < sum(best.values()) - 1e-9):
            best = dict.fromkeys(names, delta)
    return best


def joint_fixes(design: Design, shortfall: Shortfall, margin_mm: float = 0.0) -> tuple[Fix, ...]:
    """What makes a joint too narrow fit: the widening (chain) or the move of the outline's
    points (outline), ``margin_mm`` more than the least, then the alternatives that fit."""
    name, n_lanes = shortfall.joint, shortfall.lanes
    if _fits(design, name, n_lanes):
        return (Fix("nothing else to change: the fixes before this one make it fit", ()),)
    out: list[Fix] = []
    if design.linkage.chain is not None:
        near, far = shortfall.links
        widen = chain_widening(design, name, near, far, n_lanes, shortfall.missing_mm)
        if widen:
            widen = {n: d + margin_mm for n, d in widen.items()}
            fields = _chain_width_fields(design)
            note = " and ".join(f"link {n!r} {d:.2f} mm wider" for n, d in widen.items())
            out.append(Fix(note, tuple((fields[n][0], round(fields[n][1] + d, 2)) for n, d in widen.items())))
    else:
        out += outline_moves(design, shortfall, margin_mm)
    return tuple(out + [f for f in _alternatives(design, shortfall) if _applied_fits(design, f, name, n_lanes)])


def outline_moves(design: Design, shortfall: Shortfall, margin_mm: float = 0.0) -> list[Fix]:
    """The least move outward of the outline points that end an outline joint's span, at
    whichever end needs less (the far end from the wall on a tie): square to the longest of their
    edges, so a straight side stays straight and moves parallel to itself."""
    name, n_lanes = shortfall.joint, shortfall.lanes
    outline = design.linkage.outline
    assert outline is not None
    regions = build_regions(design, build_linkage(design), only=(name,))
    frame = regions.regions[name].frame
    lo, hi = regions.regions[name].s_range
    most = MOST_WIDENING_FACTOR * shortfall.missing_mm + MOST_WIDENING_MARGIN_MM
    best: Fix | None = None
    best_delta = math.inf
    for end, sign in ((hi, 1.0), (lo, -1.0)):
        moved = binding_points(regions, name, (end,))
        if not moved or set(moved) & set(binding_points(regions, name, (lo if sign > 0 else hi,))):
            continue

        out = _outward(outline.points_mm, moved, (sign * frame.axis[0], sign * frame.axis[1]))

        def changes(delta: float, moved: tuple[int, ...] = moved, out: tuple[float, float] = out) -> tuple[Change, ...]:
            step = (delta * out[0], delta * out[1])
            return tuple((("linkage", "outline", "points_mm", i),
                          (round(outline.points_mm[i][0] + step[0], 2), round(outline.points_mm[i][1] + step[1], 2)))
                         for i in moved)

        def trial(delta: float, changes: Callable[[float], tuple[Change, ...]] = changes) -> bool:
            changed = variant(design, changes(delta))
            return changed is not None and _fits(changed, name, n_lanes)

        delta = _least(trial, most)
        if delta is not None and delta < best_delta - 1e-9:
            best_delta = delta
            delta += margin_mm
            points = ", ".join(f"[{i}]" for i in moved)
            best = Fix(f"the outline's points_mm {points} {delta:.2f} mm further out", changes(delta))
    return [] if best is None else [best]


def _outward(points: tuple[tuple[float, float], ...], moved: tuple[int, ...], along: tuple[float, float]) -> tuple[float, float]:
    """The unit normal of the longest edge between two ``moved`` points, on the side of
    ``along`` (``along`` itself when no two are neighbours)."""
    edges = [(i, j) for i in moved for j in moved if j == (i + 1) % len(points)]
    if not edges:
        return along
    i, j = max(edges, key=lambda e: math.dist(points[e[0]], points[e[1]]))
    dx, dy = points[j][0] - points[i][0], points[j][1] - points[i][1]
    length = math.hypot(dx, dy)
    normal = (-dy / length, dx / length)
    return normal if normal[0] * along[0] + normal[1] * along[1] > 0 else (-normal[0], -normal[1])


def _applied_fits(design: Design, fix: Fix, name: str, n_lanes: int) -> bool:
    changed = variant(design, fix.changes)
    return changed is not None and _fits(changed, name, n_lanes)


def _round_down(value: float) -> float:
    return math.floor(value * 100.0 + 1e-9) / 100.0


def _alternatives(design: Design, shortfall: Shortfall) -> list[Fix]:
    """Changes to the joint's contents instead of its links: a narrower pouch (less torque), a
    narrower sensor, no sensor (on every joint when the joint uses the design's sensor)."""
    spec = next(j for j in design.joints if j.name == shortfall.joint)
    missing = shortfall.missing_mm
    out = []
    pouch_width = _round_down(spec.pouch.width_mm - missing)
    if pouch_width > 0:
        out.append(Fix(f"the pouch {missing:.2f} mm narrower (less torque)",
                       ((shortfall.field + ("pouch", "width_mm"), pouch_width),)))
    sensor = design.sensor_of(spec)
    if sensor.faces:
        own = spec.sensor is not None
        where: FieldPath = shortfall.field + ("sensor",) if own else ("sensor",)
        whose = "" if own else " (every joint's)"
        sensor_width = _round_down(sensor.width_mm - missing)
        if sensor_width > 0:
            out.append(Fix(f"the sensor{whose} {missing:.2f} mm narrower", ((where + ("width_mm",), sensor_width),)))
        out.append(Fix(f"no sensor{whose}", ((where + ("faces",), ()),)))
    return out


def channel_fixes(design: Design, shortfall: Shortfall, margin_mm: float = 0.0) -> tuple[Fix, ...]:
    """A chain link a channel leaves the edge bond of, wider by what is missing (or by two or
    three times that) so that the rebuilt layout keeps the channel in; () for an outline."""
    if design.linkage.chain is None:
        return ()
    link = shortfall.links[0]
    path, width = _chain_width_fields(design)[link]
    for k in range(1, CHANNEL_TRIES + 1):
        delta = round_up(k * shortfall.missing_mm + margin_mm)
        change = ((path, round(width + delta, 2)),)
        widened = variant(design, change)
        if widened is not None and _channel_fits(widened, shortfall.joint):
            return (Fix(f"link {link!r} {delta:.2f} mm wider", change),)
    return ()


def _channel_fits(design: Design, joint: str) -> bool:
    try:
        build_laminate(design)
    except LayoutError as err:
        return all(s.kind == "channel" and s.joint != joint for s in err.shortfalls)
    except DesignError:
        return False
    return True


def all_fixes(error: LayoutError) -> tuple[Change, ...]:
    """Every change that fixes ``error``'s shortfalls at once: what :func:`explained` made (else
    the first fix of each, a field changed twice at its later value)."""
    if error.fix_all:
        return error.fix_all
    merged: dict[FieldPath, Value] = {}
    for shortfall in error.shortfalls:
        if shortfall.fixes:
            merged.update(shortfall.fixes[0].changes)
    return tuple(merged.items())
