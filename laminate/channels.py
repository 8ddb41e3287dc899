"""Fluidic channels: one from every pouch to its own inlet port on the base link.

A channel leaves its pouch on the parent side, crosses each joint between it and the base in a
lane beside that joint's pouch (lanes are reserved by :mod:`laminate.joint_layout`), and ends in
a port pad in a row on the base link. Lane order is the same at every joint (channels of deeper
pouches further left), so channels never cross between joints; the last stretch to the ports is
a staircase fan-out whose steps are one channel pitch apart. Both faces use the same plan.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapely.geometry import LineString, Point, Polygon

from laminate.joint_layout import JointLayout
from laminate.linkage import FlatJoint, FlatLinkage, Vec
from laminate.spec import Design

# Straight run of a channel out of a joint region before it turns, mm: keeps the turn clear
# of the seal band of the pouch it passes.
RUN_OUT_MM = 1.0


@dataclass(frozen=True)
class Channel:
    joint: str
    """the joint whose pouch this channel feeds"""
    centreline: LineString
    """from inside the pouch to the port centre, mm"""
    polygon: Polygon
    """the open channel, ``channels.width_mm`` wide"""
    port_centre: Vec
    port: Polygon
    """the port pad"""


def lane_orders(linkage: FlatLinkage) -> dict[str, list[str]]:
    """For each joint, the joints whose channels pass through it, left to right."""
    orders: dict[str, list[str]] = {}
    for joint in reversed(linkage.joints):  # children before parents
        order: list[str] = []
        for child in linkage.children(joint.child):
            order += orders[child.name] + [child.name]
        orders[joint.name] = order
    return orders


def _exit(layout: JointLayout, design: Design) -> float:
    """Depth (t, negative) at which channels leave this joint's region toward the parent."""
    return -(layout.half_length_mm + RUN_OUT_MM)


def route_channels(design: Design, linkage: FlatLinkage, layouts: dict[str, JointLayout]) -> tuple[Channel, ...]:
    """Route one channel per pouch (the same on both faces), in joint order."""
    width = design.channels.width_mm
    pitch = width + design.channels.min_bond_mm
    orders = lane_orders(linkage)
    pad_radius = design.ports.tube_od_mm / 2.0 + design.ports.pad_margin_mm
    ports = _port_rows(design, linkage, layouts, orders, pitch, pad_radius)

    channels = []
    for joint in linkage.joints:
        layout = layouts[joint.name]
        interior = list(layout.pouch_interior.exterior.coords)
        s_in = min(joint.to_local(c)[0] for c in interior) + width / 2.0
        half = joint.spec.pouch.length_mm / 2.0
        points: list[Vec] = [joint.to_plane(s_in, -half + width / 2.0), joint.to_plane(s_in, _exit(layout, design))]
        ancestors = linkage.path_to_base(joint.parent)
        for ancestor in ancestors:
            lane = layouts[ancestor.name].lane_s[orders[ancestor.name].index(joint.name)]
            a_layout = layouts[ancestor.name]
            points.append(ancestor.to_plane(lane, a_layout.half_length_mm + RUN_OUT_MM))
            points.append(ancestor.to_plane(lane, _exit(a_layout, design)))
        points += ports[joint.name][1]
        line = LineString(_dedupe(points))
        polygon = line.buffer(width / 2.0, cap_style="flat", join_style="mitre")
        centre = ports[joint.name][0]
        pad = Point(centre).buffer(pad_radius, quad_segs=16)
        channels.append(Channel(joint.name, line, polygon, centre, pad))
    return tuple(channels)


def _port_rows(design, linkage, layouts, orders, pitch, pad_radius) -> dict[str, tuple[Vec, list[Vec]]]:
    """For each pouch: its port centre and the fan-out points from its lane at the base joint."""
    out: dict[str, tuple[Vec, list[Vec]]] = {}
    port_pitch = max(2 * pad_radius + design.channels.min_bond_mm, pitch)
    for root in linkage.children(linkage.base):
        layout = layouts[root.name]
        feeds = orders[root.name] + [root.name]
        n = len(feeds)
        interior = list(layout.pouch_interior.exterior.coords)
        s_own = min(root.to_local(c)[0] for c in interior) + design.channels.width_mm / 2.0
        lanes = list(layout.lane_s) + [s_own]
        exit_t = _exit(layout, design)
        row_t = exit_t - n * pitch - pad_radius - RUN_OUT_MM
        lo, hi = layout.s_range
        span = (n - 1) * port_pitch
        centre = (lo + hi) / 2.0
        port_s = [centre - span / 2.0 + k * port_pitch for k in range(n)]
        if span + 2 * pad_radius > hi - lo or not linkage.link(linkage.base).polygon.contains(
            Point(root.to_plane(centre, row_t - pad_radius))
        ):
            raise design.error(
                f"the base link has no room for a row of {n} port pads ({2 * pad_radius:.2f} mm each, "
                f"{port_pitch:.2f} mm pitch, {abs(row_t) + pad_radius:.1f} mm behind joint {root.name!r}); "
                "make the base link longer or wider",
                ("linkage",),
            )
        # staircase fan-out to the port row. Channels moving right turn deepest from the left,
        # channels moving left deepest from the right: then no horizontal run crosses a vertical.
        right = sorted(k for k in range(n) if port_s[k] >= lanes[k])
        left = sorted((k for k in range(n) if port_s[k] < lanes[k]), reverse=True)
        for group in (right, left):
            for rank, k in enumerate(group):
                turn = exit_t - RUN_OUT_MM - (len(group) - 1 - rank) * pitch
                fan = [root.to_plane(lanes[k], turn), root.to_plane(port_s[k], turn), root.to_plane(port_s[k], row_t)]
                out[feeds[k]] = (root.to_plane(port_s[k], row_t), fan)
    return out


def _dedupe(points: list[Vec]) -> list[Vec]:
    out = [points[0]]
    for p in points[1:]:
        if abs(p[0] - out[-1][0]) > 1e-9 or abs(p[1] - out[-1][1]) > 1e-9:
            out.append(p)
    return out
