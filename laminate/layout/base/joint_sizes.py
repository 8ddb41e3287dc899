"""What the design's numbers make of a joint before any geometry: how far across its gap it
reaches, how long its pouch group is along the axis, and where its own channel runs in."""

from __future__ import annotations

from laminate.design.spec import Design, JointBase
from laminate.design.welds import bond_weld_mm

# Clearance round each sensor package in the pouch-layer window it drops into, mm: the package
# is cut to 1 cm x 1 cm by hand (thesis 1.1.2), so allow for its tolerance.
WINDOW_CLEARANCE_MM = 0.5


def joint_half_length_mm(design: Design, spec: JointBase) -> float:
    """Half the extent across the gap of what a joint holds: pouch with seal, sensor window, mm."""
    pouch = spec.pouch
    sensor = design.sensor_of(spec)
    window = sensor.length_mm / 2.0 + WINDOW_CLEARANCE_MM if sensor.faces else 0.0
    return max(pouch.length_mm / 2.0 + pouch.seal_margin_mm, window)


def entry_t(design: Design, spec: JointBase) -> float:
    """Routing ``t`` of the own channel's run into its pouch: a bond and half a channel width
    below the pouch's seal path (half a weld outside the interior), so the run is bonded from
    the interior it does not enter, mm."""
    ch = design.channels
    return -(spec.pouch.length_mm / 2.0 + bond_weld_mm(design) / 2.0 + ch.min_bond_mm + ch.width_mm / 2.0)


def bottom_t(design: Design, spec: JointBase, half_length: float) -> float:
    """The lowest ``t`` of what a joint holds on its near side: its region, and its own channel's
    run into the pouch from below (see :func:`entry_t`), mm."""
    return min(-half_length, entry_t(design, spec) - design.channels.width_mm / 2.0)


def group_mm(design: Design, spec: JointBase) -> float:
    """The pouch group's length along the axis, mm."""
    pouch = spec.pouch
    sensor = design.sensor_of(spec)
    span = sensor.spacing_mm + sensor.width_mm + WINDOW_CLEARANCE_MM if sensor.faces else 0.0
    return pouch.width_mm + 2 * pouch.seal_margin_mm + span


def group_parts(design: Design, spec: JointBase) -> str:
    pouch = spec.pouch
    sensor = design.sensor_of(spec)
    parts = [f"pouch {pouch.width_mm:g} + seals 2 x {pouch.seal_margin_mm:g}"]
    if sensor.faces:
        parts.append(f"sensor {sensor.width_mm:g} + spacing {sensor.spacing_mm:g} + window {WINDOW_CLEARANCE_MM:g}")
    return " + ".join(parts)
