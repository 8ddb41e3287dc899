"""Where each joint's pouches, sensor pads and passing channels sit along its axis.

Along the axis (``s``, from the joint's left edge seen walking from parent to child) a joint
holds, in order: an edge bond, the lanes of the channels that pass through it to pouches further
out, the pouch with its seal margin, the sensor spacing and the sensor pad, and an edge bond.
The pouch and sensor sit centred in what the lanes leave free. The top and bottom faces use the
same plan, so the antagonistic pouches lie exactly over each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Polygon

from laminate.errors import DesignError
from laminate.linkage import FlatJoint, FlatLinkage
from laminate.spec import Design

FACES = ("top", "bottom")
# Lines parallel to the axis at which the outline's width is sampled across the joint region.
WIDTH_SAMPLES = 9


@dataclass(frozen=True)
class JointLayout:
    """The plan of one joint, in plane coordinates (mm)."""

    joint: FlatJoint
    pouch_interior: Polygon
    """the inflating region: ``pouch.length_mm`` across the gap x ``pouch.width_mm`` along it"""
    pouch_footprint: Polygon
    """the interior grown by the seal margin"""
    sensor_pads: dict[str, Polygon]
    """face -> the sensor package outline spanning the gap beside the pouch"""
    lane_s: tuple[float, ...]
    """axis coordinates of the channel lanes through this joint, left to right, mm"""
    region: Polygon
    """the joint region: the outline within the pouch/sensor half-length of the axis"""
    half_length_mm: float
    """half the joint region's extent across the gap, mm"""
    s_range: tuple[float, float]
    """the usable interval along the axis across the whole joint region, mm"""

    @property
    def name(self) -> str:
        return self.joint.name


def _rect(joint: FlatJoint, s0: float, s1: float, t0: float, t1: float) -> Polygon:
    return Polygon([joint.to_plane(s0, t0), joint.to_plane(s1, t0), joint.to_plane(s1, t1), joint.to_plane(s0, t1)])


def usable_interval(outline: Polygon, joint: FlatJoint, half_length: float) -> tuple[float, float]:
    """The interval of ``s`` over which every line across the joint region stays in the outline."""
    lo, hi = -np.inf, np.inf
    reach = joint.chord_length_mm + 4 * half_length + 10.0
    for t in np.linspace(-half_length, half_length, WIDTH_SAMPLES):
        line = LineString([joint.to_plane(-reach, t), joint.to_plane(reach, t)])
        cut = line.intersection(outline)
        pieces = [g for g in getattr(cut, "geoms", [cut]) if isinstance(g, LineString) and not g.is_empty]
        if not pieces:
            return (0.0, 0.0)
        # the piece nearest the joint's middle
        spans = []
        for piece in pieces:
            ss = [joint.to_local(c)[0] for c in piece.coords]
            spans.append((min(ss), max(ss)))
        span = min(spans, key=lambda sp: 0 if sp[0] <= 0 <= sp[1] else min(abs(sp[0]), abs(sp[1])))
        lo, hi = max(lo, span[0]), min(hi, span[1])
    return (float(lo), float(hi))


def layout_joints(design: Design, linkage: FlatLinkage) -> dict[str, JointLayout]:
    """Plan every joint. Raises :class:`DesignError` naming the joint when something does not fit."""
    lanes_needed = _lanes_through(linkage)
    pitch = design.channels.width_mm + design.channels.min_bond_mm
    edge = design.channels.min_bond_mm
    layouts: dict[str, JointLayout] = {}
    for joint in linkage.joints:
        spec = joint.spec
        pouch = spec.pouch
        sensor = design.sensor_of(spec)
        seal = pouch.seal_margin_mm
        half_length = max(pouch.length_mm / 2.0 + seal, sensor.length_mm / 2.0 if sensor.faces else 0.0)
        lo, hi = usable_interval(linkage.outline, joint, half_length)
        lanes = lanes_needed[joint.name]
        sensor_span = sensor.spacing_mm + sensor.width_mm if sensor.faces else 0.0
        group = pouch.width_mm + 2 * seal + sensor_span
        need = 2 * edge + lanes * pitch + group
        have = hi - lo
        loc = design.joint_field(joint.name)
        if need > have + 1e-9:
            parts = [f"pouch {pouch.width_mm:g} + seals 2 x {seal:g}"]
            if sensor.faces:
                parts.append(f"sensor {sensor.width_mm:g} + spacing {sensor.spacing_mm:g}")
            if lanes:
                parts.append(f"{lanes} passing channel(s) x {pitch:g}")
            parts.append(f"edge bonds 2 x {edge:g}")
            raise design.error(
                f"joint {joint.name!r} is too narrow: it needs {need:.2f} mm along its axis "
                f"({' + '.join(parts)}) but the links give {max(have, 0):.2f} mm within "
                f"{half_length:.2f} mm of the axis; {need - max(have, 0):.2f} mm missing",
                loc,
            )
        lane_s = tuple(lo + edge + design.channels.width_mm / 2.0 + k * pitch for k in range(lanes))
        free_lo = lo + edge + lanes * pitch
        free_hi = hi - edge
        start = (free_lo + free_hi - group) / 2.0
        p0, p1 = start + seal, start + seal + pouch.width_mm
        interior = _rect(joint, p0, p1, -pouch.length_mm / 2.0, pouch.length_mm / 2.0)
        footprint = _rect(joint, p0 - seal, p1 + seal, -pouch.length_mm / 2.0 - seal, pouch.length_mm / 2.0 + seal)
        pads = {}
        if sensor.faces:
            q0 = p1 + seal + sensor.spacing_mm
            pad = _rect(joint, q0, q0 + sensor.width_mm, -sensor.length_mm / 2.0, sensor.length_mm / 2.0)
            pads = {face: pad for face in sensor.faces}
        region = linkage.outline.intersection(_rect(joint, lo - 1.0, hi + 1.0, -half_length, half_length))
        layouts[joint.name] = JointLayout(joint, interior, footprint, pads, lane_s, region, half_length, (lo, hi))
    return layouts


def _lanes_through(linkage: FlatLinkage) -> dict[str, int]:
    """How many channels cross each joint on their way to pouches further out (per face)."""
    counts = {joint.name: 0 for joint in linkage.joints}
    for joint in linkage.joints:
        for ancestor in linkage.path_to_base(joint.parent):
            counts[ancestor.name] += 1
    return counts
