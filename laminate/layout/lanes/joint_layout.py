"""Where each joint's pouch and sensor pads sit along its axis, beside the lanes crossing it.

Along the axis (routing ``s``, from the channels' wall) a joint holds, in order: the lanes of the
channels passing to pouches further out (their band along the wall, see :mod:`laminate.layout.lanes.lanes`),
then its *pouch group*: the pouch with its seal margin, the sensor spacing, the sensor pad and
its window clearance. The group needs its whole length over the whole joint region, an edge
bond from the outline and a bond from the lanes; it sits centred in the widest stretch of the
region that gives that. The top and bottom faces use the same plan, so the antagonistic pouches
lie exactly over each other. The pouch's own channel comes in from the near side, running
along a bond and half a channel below the pouch interior into its wall-side end.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.design.welds import bond_weld_mm
from laminate.layout.base.frames import full_height_intervals
from laminate.layout.base.joint_sizes import group_mm
from laminate.layout.base.walls import band
from laminate.layout.linkage.links import FlatJoint
from laminate.layout.regions.joint_regions import JointRegion, JointRegions, RouteFrame

# How much further than the lanes' band reaches the wall is kept round a joint, mm.
NEAR_MARGIN_MM = 5.0


@dataclass(frozen=True)
class JointLayout:
    """The plan of one joint, in plane coordinates (mm)."""

    joint: FlatJoint
    pouch_interior: Polygon
    """the sealed, inflating region: ``pouch.length_mm`` across the gap x ``pouch.width_mm``
    along it, inside the seal weld (what the joint physics and the adhesive cut-out use)"""
    pouch_footprint: Polygon
    """the interior grown by the seal margin"""
    sensor_pads: dict[str, Polygon]
    """face -> the sensor package outline spanning the gap beside the pouch"""
    region: Polygon
    """the joint region: the joint's links and gap within ``half_length_mm`` of the axis"""
    half_length_mm: float
    """half the joint region's extent across the gap, mm"""
    s_range: tuple[float, float]
    """the interval along the axis the links give across the whole joint region, mm"""
    free_s_range: tuple[float, float] = (0.0, 0.0)
    """the part of ``s_range`` left for the pouch group by the lanes and edge bonds, mm"""
    frame: RouteFrame | None = None
    """the routing frame the ``s`` values are measured in"""
    pouch_bonds: dict[str, Polygon] = field(default_factory=dict)
    """face -> the region inside the seal weld's centre line, the bond path drawn: the interior
    grown by half that face's weld (:func:`bond_region`), so the weld lies outside the interior"""

    @property
    def name(self) -> str:
        return self.joint.name


def bond_region(interior: Polygon, weld_mm: float) -> Polygon:
    """The region a seal path of weld width ``weld_mm`` is drawn round so that it seals exactly
    ``interior``: the weld is centred on its path, so the path runs half a weld outside, mm."""
    return interior.buffer(weld_mm / 2.0, join_style="mitre")


def lanes_band(design: Design, region: JointRegion, walk: LineString, n_lanes: int) -> BaseGeometry | None:
    """What the ``n_lanes`` channels crossing a joint take beside its wall: their band along
    ``walk`` (the corridor's wall) and a bond beyond the last, near the joint; None for none.
    The walk is clipped so far from the region that the band's ends never reach it."""
    if not n_lanes:
        return None
    ch = design.channels
    width = n_lanes * (ch.width_mm + ch.min_bond_mm) + ch.min_bond_mm
    near = walk.intersection(region.region.buffer(region.half_length_mm + width + NEAR_MARGIN_MM))
    pieces = [g for g in getattr(near, "geoms", [near]) if isinstance(g, LineString) and g.length > 0]
    if not pieces:
        return None
    middle = region.region.centroid
    return band(min(pieces, key=lambda g: g.distance(middle)), width)


def free_span(region: JointRegion, taken: BaseGeometry | None) -> tuple[float, float]:
    """The widest stretch of ``s`` over which the whole region's height is free of the outline's
    edge bond and of ``taken`` (the lanes), mm; (0, 0) when there is none."""
    free = region.inner if taken is None else region.inner.difference(taken)
    if free.is_empty:
        return (0.0, 0.0)
    frame = region.frame
    c0, c1 = frame.chord_s
    reach = 3.0 * region.half_length_mm + 5.0
    h = region.half_length_mm
    spans = full_height_intervals(frame, free, c0 - reach, c1 + reach, -h, h)
    if not spans:
        return (0.0, 0.0)
    return max(spans, key=lambda sp: (round(sp[1] - sp[0], 9), -sp[0]))


def make_layout(design: Design, region: JointRegion, span: tuple[float, float]) -> JointLayout:
    """The pouch group centred in ``span`` (which must hold it)."""
    frame = region.frame
    spec = frame.joint.spec
    pouch = spec.pouch
    sensor = design.sensor_of(spec)
    seal = pouch.seal_margin_mm
    group = group_mm(design, spec)
    start = (span[0] + span[1] - group) / 2.0
    p0, p1 = start + seal, start + seal + pouch.width_mm
    half = pouch.length_mm / 2.0
    interior = frame.rect(p0, p1, -half, half)
    footprint = frame.rect(p0 - seal, p1 + seal, -half - seal, half + seal)
    pads: dict[str, Polygon] = {}
    if sensor.faces:
        q0 = p1 + seal + sensor.spacing_mm
        pad = frame.rect(q0, q0 + sensor.width_mm, -sensor.length_mm / 2.0, sensor.length_mm / 2.0)
        pads = dict.fromkeys(sensor.faces, pad)
    bonds = {face: bond_region(interior, bond_weld_mm(design, face)) for face in ("top", "bottom")}
    return JointLayout(
        frame.joint, interior, footprint, pads, region.region, region.half_length_mm,
        region.s_range, span, frame, bonds,
    )


def place_pouch(regions: JointRegions, name: str, taken: BaseGeometry | None) -> JointLayout | tuple[float, float]:
    """The joint's layout, or the widest free span when its pouch group does not fit there."""
    region = regions.regions[name]
    span = free_span(region, taken)
    if span[1] - span[0] + 1e-9 < group_mm(regions.design, region.frame.joint.spec):
        return span
    return make_layout(regions.design, region, span)
