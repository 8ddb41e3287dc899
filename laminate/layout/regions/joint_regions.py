"""Joint regions: what the outline really leaves round each joint axis, on both sides.

A joint's region is the band of the outline within ``half_length`` of its axis (the pouch with its
seal, or the sensor window, whichever reaches further across the gap), limited to the joint's
two links and its own gap, and to the piece round the chord (another arm of the outline that
the band happens to reach is not this joint's). Everything downstream measures against it
exactly: where a step, a slant, a heading change or a concave corner eats into the band, the
interval along the axis it leaves shrinks by exactly that much.

Routing frames: channels run from the port link outward, so at each joint the side toward the
port link is the *near* side. ``RouteFrame`` is the joint's frame turned so that ``t`` grows from
the near side to the far side and ``s`` grows from the channels' wall (their left, walking
outward) to the other side; when the port link is the base (the default) it is the joint frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.layout.base.frames import Vec, full_height_intervals
from laminate.layout.base.joint_sizes import joint_half_length_mm
from laminate.layout.linkage.links import FlatJoint, FlatLinkage

# How far along the axis past the chord a region's box reaches, beyond what the half-length's
# slant needs, mm (so a slanted outline is cut by the box's sides nowhere near the chord).
BOX_MARGIN_MM = 5.0


@dataclass(frozen=True)
class RouteFrame:
    """A joint's frame for routing: ``t`` from the near (port) side to the far side, mm."""

    joint: FlatJoint
    near: str
    """the link on the port side"""
    far: str
    sign: float
    """+1 when the near link is the joint's parent"""

    @property
    def origin(self) -> Vec:
        return self.joint.origin

    @property
    def axis(self) -> Vec:
        return (self.sign * self.joint.axis[0], self.sign * self.joint.axis[1])

    @property
    def normal(self) -> Vec:
        return (self.sign * self.joint.normal[0], self.sign * self.joint.normal[1])

    def to_local(self, point: Sequence[float]) -> Vec:
        s, t = self.joint.to_local(point)
        return (self.sign * s, self.sign * t)

    def to_plane(self, s: float, t: float) -> Vec:
        return self.joint.to_plane(self.sign * s, self.sign * t)

    def locals(self, coords: np.ndarray) -> np.ndarray:
        """(s, t) of an (n, 2) array of plane points."""
        d = np.asarray(coords, dtype=float) - self.origin
        return np.stack([d @ np.asarray(self.axis), d @ np.asarray(self.normal)], axis=1)

    def rect(self, s0: float, s1: float, t0: float, t1: float) -> Polygon:
        return Polygon([self.to_plane(s0, t0), self.to_plane(s1, t0), self.to_plane(s1, t1), self.to_plane(s0, t1)])

    @property
    def chord_s(self) -> tuple[float, float]:
        """The chord's ends along ``s``, low first, mm."""
        a, b = (self.to_local(c)[0] for c in (self.joint.chord.coords[0], self.joint.chord.coords[-1]))
        return (min(a, b), max(a, b))

    def line(self, t: float, s0: float, s1: float) -> LineString:
        return LineString([self.to_plane(s0, t), self.to_plane(s1, t)])


@dataclass(frozen=True)
class JointRegion:
    """What the outline leaves round one joint (plane coordinates, mm)."""

    frame: RouteFrame
    half_length_mm: float
    """half the region's extent across the gap, mm"""
    region: Polygon
    """the joint's links and gap within ``half_length_mm`` of the axis, round the chord"""
    inner: BaseGeometry
    """``region`` less an edge bond from the outline and from other joints' gaps"""
    s_range: tuple[float, float]
    """the interval of ``s`` over which every line across the region stays in the outline, mm"""

    @property
    def name(self) -> str:
        return self.frame.joint.name


@dataclass(frozen=True)
class JointRegions:
    """The flat linkage with every joint's region and routing frame."""

    design: Design
    linkage: FlatLinkage
    port_link: str
    regions: dict[str, JointRegion]

    def frame(self, joint: str) -> RouteFrame:
        return self.regions[joint].frame


def route_frames(linkage: FlatLinkage, port_link: str) -> dict[str, RouteFrame]:
    """Each joint's routing frame, with the port link's side near."""
    near_side: dict[str, str] = {}
    seen = {port_link}
    frontier = [port_link]
    by_link: dict[str, list[FlatJoint]] = {}
    for joint in linkage.joints:
        by_link.setdefault(joint.parent, []).append(joint)
        by_link.setdefault(joint.child, []).append(joint)
    while frontier:
        link = frontier.pop(0)
        for joint in by_link.get(link, []):
            if joint.name in near_side:
                continue
            near_side[joint.name] = link
            other = joint.child if link == joint.parent else joint.parent
            seen.add(other)
            frontier.append(other)
    out = {}
    for joint in linkage.joints:
        near = near_side[joint.name]
        far = joint.child if near == joint.parent else joint.parent
        out[joint.name] = RouteFrame(joint, near, far, 1.0 if near == joint.parent else -1.0)
    return out


def build_regions(
    design: Design, linkage: FlatLinkage, port_link: str | None = None, only: tuple[str, ...] | None = None
) -> JointRegions:
    """Every joint's region (or those named in ``only``). ``port_link`` defaults to the design's
    (``ports.link``, else the base)."""
    port_link = port_link or design.port_link
    frames = route_frames(linkage, port_link)
    gaps = [joint.gap for joint in linkage.joints]
    gap_tree = shapely.STRtree(gaps)
    names = [joint.name for joint in linkage.joints]
    edge = design.channels.min_bond_mm
    regions = {}
    for joint in linkage.joints:
        if only is not None and joint.name not in only:
            continue
        frame = frames[joint.name]
        half = joint_half_length_mm(design, joint.spec)
        c0, c1 = frame.chord_s
        reach = 3.0 * half + BOX_MARGIN_MM
        box = frame.rect(c0 - reach, c1 + reach, -half - edge - 1.0, half + edge + 1.0)
        local = linkage.outline.intersection(box)
        others = [gaps[int(i)] for i in gap_tree.query(box) if names[int(i)] != joint.name]
        if others:
            local = local.difference(shapely.union_all(others))
        middle = Point(joint.chord.interpolate(0.5, normalized=True))
        pieces = [g for g in getattr(local, "geoms", [local]) if isinstance(g, Polygon)]
        local = min(pieces, key=lambda g: g.distance(middle))
        tight = frame.rect(c0 - reach, c1 + reach, -half, half)
        region = local.intersection(tight)
        if not isinstance(region, Polygon):
            region = min((g for g in getattr(region, "geoms", []) if isinstance(g, Polygon)), key=lambda g: g.distance(middle))
        # the edge bond is kept from the outline and from other gaps, never from this box's sides
        inner = local.buffer(-edge, join_style="mitre").intersection(tight)
        spans = full_height_intervals(frame, region, c0 - reach, c1 + reach, -half, half)
        s_range = _span_at(spans, 0.0)
        regions[joint.name] = JointRegion(frame, half, region, inner, s_range)
    return JointRegions(design, linkage, port_link, regions)


def _span_at(spans: list[tuple[float, float]], s: float) -> tuple[float, float]:
    """The span holding ``s``, else the widest (0, 0 when there is none)."""
    if not spans:
        return (0.0, 0.0)
    for lo, hi in spans:
        if lo <= s <= hi:
            return (lo, hi)
    return max(spans, key=lambda sp: sp[1] - sp[0])
