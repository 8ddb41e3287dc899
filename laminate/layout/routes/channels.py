"""Routes: one fluidic channel from every pouch, on each face, to its own port, from the lane plan.

The top and bottom pouches of a joint lie over each other and so do their channels, lane for
lane, except at the ports (see :mod:`laminate.layout.lanes.ports`), which stand apart for the two faces.
A channel is drawn from its port outward: from its mouth or pad along the staircase to its lane,
then along each corridor it runs in (see :mod:`laminate.layout.lanes.lanes`) at that corridor's offset for
it, passing from one corridor to the next on the axis of the joint where they meet, and at its
own joint off the wall into the near end of its pouch: along the line a bond below the pouch
interior to the interior's wall-side end, then up into it. Where the lane already runs at that
height (a joint close behind a concave corner) it goes straight in from the side.

Channel widths and bonds are the design's (``channels.width_mm``, ``channels.min_bond_mm``, the
latter also the bond to the part edge); nothing is shrunk to fit: a channel that leaves its edge
bond is a DesignError naming the joint, the link, the place and the shortfall. The router lays
its welds exactly that width and bond apart, so a width or bond under what the films' own rules
(``Material.rules``, measured by :mod:`laminate.rules.welds`) need at that spacing is refused
before anything is routed (:func:`check_channel_sizes`), naming the field and the least value.
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring

from laminate.design.errors import round_up
from laminate.design.release_settings import release_weld_width_mm
from laminate.design.spec import Design
from laminate.layout.base.frames import Vec
from laminate.layout.base.joint_sizes import bottom_t
from laminate.layout.base.port_sizes import FACES
from laminate.layout.base.walls import first_crossing
from laminate.layout.lanes.lanes import LanePlan
from laminate.layout.lanes.shortfalls import LayoutError, Shortfall
from laminate.layout.routes.port_shapes import (
    barb_hole,
    fan_path,
    label,
    label_text,
    port_centre,
    port_edge,
    port_shape,
    tube_zone,
    turn_line,
)

# Slack when checking that channels and ports keep their edge bond, mm: the outline's vertices
# sit on a 1e-9 mm grid, so directions along its edges are good to ~1e-8 over hundreds of mm.
FIT_TOL_MM = 1e-5
# Segments per quarter turn of a channel's rounded corners: at 4 the facets leave notches that a
# width measurement by opening reads as a neck a third narrower at a 0.1 mm jog; at 8 they don't.
JOIN_SEGMENTS = 8
# Points closer than this are one point of a centre line, mm.
POINT_TOL_MM = 1e-6
# Radius of the disc that marks where a channel leaves its edge bond on a picture, mm.
MARKER_RADIUS_MM = 2.0


@dataclass(frozen=True)
class Channel:
    joint: str
    """the joint whose pouch this channel feeds"""
    face: str
    """the pouch layer it is on: top or bottom"""
    centreline: LineString
    """from the port (past the outline, for a mouth) to inside the pouch, mm"""
    polygon: Polygon
    """the open channel, ``channels.width_mm`` wide"""
    port_centre: Vec
    """where the tube goes: a mouth's middle on the part edge, or a pad's centre"""
    port: Polygon
    """the open port: the flared mouth, or the pad"""
    number: int = 0
    """the port's number, labelled beside it (1 = first joint)"""
    offset_mm: float = 0.0
    """distance of the centre line from the wall of its last corridor, mm"""
    label: BaseGeometry | None = None
    """the label strokes marked beside the port on its face's pouch layer"""
    hole: Polygon | None = None
    """barb style: the hole in the pad's outer ply"""
    port_edge: LineString | None = None
    """the straight edge of the outline the ports stand along (edge: the one the mouths cross)"""
    port_along_mm: float = 0.0
    """how far along ``port_edge`` from its first point the port's centre stands, mm"""
    tube_zone: Polygon | None = None
    """where the tube or barb lies between the port's plies, with its welds: no adhesive there
    (:func:`laminate.layout.routes.port_shapes.tube_zone`)"""

    def label_text(self) -> str:
        return label_text(self.number, self.face)


@dataclass(frozen=True)
class Routes:
    """The lane plan with every channel drawn."""

    plan: LanePlan
    channels: tuple[Channel, ...]


def check_channel_sizes(design: Design) -> None:
    """Raise, naming the field, its value and the least the films' rules need, when the router
    would lay welds against them at ``channels``' sizes, per pouch layer: the passage (width
    less one weld) against ``min_channel_width_mm``; between neighbouring channels' (and a
    window's) weld centre lines, ``min_bond_mm`` less half of each weld against
    ``min_bond_land_mm``; to the part edge, ``min_bond_mm`` less half a weld and half the
    release cut's melt against ``release_clearance_mm``. The most demanding need is named."""
    ch = design.channels
    melt = release_weld_width_mm(design)
    needs: dict[str, list[tuple[float, str, str, str, float, str]]] = {"width_mm": [], "min_bond_mm": []}
    for layer in (layer for layer in design.layers if layer.role == "pouch"):
        material = design.material_of(layer)
        rules, weld = material.rules, material.weld_width_mm("bond")
        beside = (weld + max(weld, material.weld_width_mm("cut_bond"))) / 2.0
        where = f"layer {layer.name!r} needs: less "
        rule = f"materials.{layer.material}.rules."
        # (what is taken off the value, what that is, what is left, the rule's key, its limit, the layer)
        needs["width_mm"].append((weld, f"one {weld:g} mm weld", "passage", rule + "min_channel_width_mm",
                                  rules.min_channel_width_mm, where))
        needs["min_bond_mm"] += [
            (beside, f"half of each neighbouring weld ({beside:g} mm)", "clear film between neighbouring channels' welds",
             rule + "min_bond_land_mm", rules.min_bond_land_mm, where),
            ((weld + melt) / 2.0, f"half its {weld:g} mm weld and half the release cut's {melt:g} mm melt",
             "clear film between a channel's weld and the release melt at the part edge", rule + "release_clearance_mm",
             rules.release_clearance_mm, where),
        ]
    for key, value in (("width_mm", ch.width_mm), ("min_bond_mm", ch.min_bond_mm)):
        taken, what, left, rule, limit, where = max(needs[key], key=lambda need: need[0] + need[4])
        least = round_up(taken + limit)
        if value < taken + limit - 1e-9:
            raise design.error(
                f"{value:g} mm is less than the {least:.2f} mm {where}{what}, it leaves {value - taken:.2f} mm of {left}, "
                f"where {rule} is {limit:g} mm; set channels.{key} to at least {least:.2f} mm",
                ("channels", key),
            )


def _axis_line(plan: LanePlan, joint: str) -> LineString:
    frame = plan.regions.frame(joint)
    c0, c1 = frame.chord_s
    return frame.line(0.0, c0 - 1.0, c1 + 1.0)


def _between(curve: LineString, start: LineString | None, end: LineString | None) -> list[Vec]:
    """The points of ``curve`` from its first crossing of ``start`` to its next crossing of ``end``."""
    a = 0.0 if start is None else first_crossing(curve, start)
    if a is None:
        return []
    b = curve.length if end is None else first_crossing(curve, end, a)
    if b is None:
        return []
    return [(x, y) for x, y in substring(curve, a, b).coords]


def _entry(plan: LanePlan, name: str, lane: list[Vec]) -> list[Vec]:
    """The end of a channel's lane into its own pouch (see the module docstring)."""
    from laminate.layout.base.joint_sizes import entry_t

    design = plan.design
    layout = plan.layouts[name]
    frame = plan.regions.frame(name)
    w = design.channels.width_mm
    pouch = frame.joint.spec.pouch
    s_all = [frame.to_local(c)[0] for c in layout.pouch_interior.exterior.coords]
    s_in = min(s_all) + w / 2.0
    t_in = -pouch.length_mm / 2.0 + w / 2.0
    t_x = entry_t(design, frame.joint.spec)
    curve = LineString(lane)
    # where the lane crosses the line of the run (nearest the joint); a lane that never gets
    # that far from the axis near the joint (a joint close behind a concave corner) leaves at
    # its point nearest the run's end instead, and goes in from the side
    c0, c1 = frame.chord_s
    run_line = frame.line(t_x, c0 - 1.0, c1 + 1.0)
    hit = curve.intersection(run_line)
    crossings = [curve.project(g) for g in getattr(hit, "geoms", [hit]) if isinstance(g, Point)]
    at = max(crossings) if crossings else curve.project(Point(frame.to_plane(s_in, t_x)))
    q = curve.interpolate(at)
    sq, tq = frame.to_local((q.x, q.y))
    tq = min(tq, pouch.length_mm / 2.0 - w / 2.0)
    head = [(x, y) for x, y in substring(curve, 0.0, at).coords] if at > 0 else [lane[0]]
    if len(head) >= 3:
        # a lane that runs along the axis just below the run (along a step of the outline)
        # runs on into the pouch at its own height, not up a riser shorter than a channel
        # (only at the joint: no lower than what the joint keeps clear of later bundles)
        (s1, t1), (s2, t2) = frame.to_local(head[-3]), frame.to_local(head[-2])
        low = bottom_t(design, frame.joint.spec, plan.regions.regions[name].half_length_mm)
        parallel = abs(t1 - t2) <= 1e-6 * max(1.0, abs(s1 - s2))
        if parallel and t2 >= low and 0 < tq - t2 < w + design.channels.min_bond_mm:
            head = head[:-1]
            sq, tq = s2, t2
    # a riser shorter than half a channel would end in a flat cap across the run below it, and
    # GEOS's buffer cuts a notch into the channel there: such a riser goes half a channel up
    rise = max(tq, t_in) - tq
    t_end = tq + (max(rise, w / 2.0) if rise > POINT_TOL_MM else 0.0)
    return head + [frame.to_plane(sq, tq), frame.to_plane(s_in, tq), frame.to_plane(s_in, t_end)]


def channel_line(plan: LanePlan, name: str, face: str) -> tuple[LineString, float]:
    """The centre line of the channel of joint ``name`` on ``face``, from its port into its
    pouch, and its offset in its last corridor."""
    design = plan.design
    w, b = design.channels.width_mm, design.channels.min_bond_mm
    legs = plan.legs[name]
    fan = plan.fan_of(name, face)
    points: list[Vec] = fan_path(design, fan, name, face)
    start: LineString | None = turn_line(fan, name, w)
    for index, leg in enumerate(legs):
        corridor = plan.corridors[leg]
        curve = corridor.curve(name)
        last = index + 1 == len(legs)
        end_joint = name if last else corridor.joints[-1]
        piece = _between(curve, start, _axis_line(plan, end_joint))
        if last and not piece:  # a lane along a step on its own axis need not cross it
            piece = _between(curve, start, None)
        if not piece:
            stuck = Point(points[-1])
            raise design.error(
                f"the channel of joint {name!r} cannot follow its wall through joint "
                f"{corridor.joints[0]!r} (from link {corridor.start_link!r}) beyond ({stuck.x:.1f}, {stuck.y:.1f}) mm: "
                f"the wall turns back within {corridor.offset_mm(name, w, b):.2f} mm of the outline's edge",
                design.joint_field(name),
            )
        points += piece if not last else _entry(plan, name, piece)[1:]
        start = _axis_line(plan, end_joint)
    offset_mm = plan.corridors[legs[-1]].offset_mm(name, w, b)
    return LineString(_dedupe(points)), offset_mm


def channel_polygon(line: LineString, width: float) -> Polygon:
    """The open channel round a centre line: round joins, so no part of it is further than half
    the width from the centre line (a mitre is, at a sharp turn, and reaches into the bond
    beside it)."""
    return line.buffer(width / 2.0, cap_style="flat", join_style="round", quad_segs=JOIN_SEGMENTS)


def route_channels(plan: LanePlan) -> Routes:
    """One channel per pouch and face, in joint order, top before bottom."""
    design = plan.design
    w = design.channels.width_mm
    outline = plan.linkage.outline
    channels = []
    for number, joint in enumerate(plan.linkage.joints, start=1):
        name = joint.name
        for face in FACES:
            fan = plan.fan_of(name, face)
            edge_line = port_edge(fan)
            line, offset_mm = channel_line(plan, name, face)
            port = port_shape(design, fan, name, face, outline)
            strokes = label(design, fan, name, face, label_text(number, face))
            centre = port_centre(fan, name, face)
            channels.append(Channel(
                name, face, line, channel_polygon(line, w), centre, port, number, offset_mm,
                strokes, barb_hole(fan, name, face), edge_line, edge_line.project(Point(centre)),
                tube_zone(design, fan, name, face),
            ))
    _check_inside(plan, channels)
    return Routes(plan, tuple(channels))


def _check_inside(plan: LanePlan, channels: list[Channel]) -> None:
    """Raise a LayoutError naming, for every joint whose channel leaves the outline's edge bond,
    the link and the worst place (measured as the true distance to the edge, which an eroded
    outline overstates at its inside corners). A mouth crosses its own edge; it keeps the bond
    from every other."""
    design = plan.design
    linkage = plan.linkage
    edge = design.channels.min_bond_mm
    boundary = linkage.outline.exterior
    against: BaseGeometry
    worst: dict[str, Shortfall] = {}
    for channel in channels:
        mouth_edge = plan.fan_of(channel.joint, channel.face).mouth_edge
        shape, against = shapely.union_all([channel.polygon, channel.port]), boundary
        if mouth_edge is not None:  # the mouth crosses the edge; everything else keeps the bond from it
            shape, against = shape.intersection(linkage.outline), boundary.difference(channel.port.buffer(edge))
        inside = mouth_edge is not None or linkage.outline.covers(shape)
        clear = float(shape.distance(against)) if inside else 0.0
        if clear >= edge - FIT_TOL_MM:
            continue
        outside = shape.difference(linkage.outline)
        if outside.is_empty or mouth_edge is not None:
            depth = edge - clear
            spot = shapely.shortest_line(shape, against).interpolate(0.0)
        else:
            depth = edge + float(outside.hausdorff_distance(outside.intersection(boundary.buffer(1e-9))))
            spot = outside.representative_point()
        link = min(linkage.links, key=lambda candidate: candidate.polygon.distance(spot)).name
        missing = round_up(depth)
        message = (
            f"the channel of joint {channel.joint!r} does not fit in link {link!r}: at "
            f"({spot.x:.1f}, {spot.y:.1f}) mm it comes {missing:.2f} mm too close to the edge "
            f"(it needs {design.channels.width_mm:g} mm width and {edge:g} mm edge bond at offset "
            f"{channel.offset_mm:.2f} mm from the wall)"
        )
        if channel.joint not in worst or missing > worst[channel.joint].missing_mm:
            worst[channel.joint] = Shortfall("channel", channel.joint, (link,), missing, "across", (spot.x, spot.y), message,
                                             design.joint_field(channel.joint), spot.buffer(MARKER_RADIUS_MM),
                                             hint=f"make the link {missing:.2f} mm wider there")
    if worst:
        raise LayoutError(tuple(worst.values()), plan.regions)


def _dedupe(points: list[Vec]) -> list[Vec]:
    out = [points[0]]
    for p in points[1:]:
        if abs(p[0] - out[-1][0]) > POINT_TOL_MM or abs(p[1] - out[-1][1]) > POINT_TOL_MM:
            out.append(p)
    return out
