"""What a design's pumps sustain, without simulating them: each joint's largest sustained pouch
pressure, the weaker DC gain of its two pumps at the 12 V supply (docs/model.md §8, **One
pressure**). ``laminate check`` and the build's torque plot show torques at it; the simulators
plan with the same number from their pump models (``kinematics.plant.pump.sustained_pressure_psi``,
``kinematics.sim.design_plant.ChainModel.p_max_psi``). Pressures psi as in the thesis's maps,
kPa out."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from laminate.joint_physics.units import KPA_PER_PSI

if TYPE_CHECKING:
    from laminate.design.spec import Design

# The pumps' supply, V (thesis 2.2, 5.2: V_in in [0, 12] V).
SUPPLY_V = 12.0
# DC gain of a pump with no identified map, psi/V: the diagonal A_p[0,0] the thesis measured (eq 7),
# which Table 2's pump model is made to have (its b_m, kinematics.plant.pump).
DEFAULT_PUMP_GAIN_PSI_PER_V = 0.2


def sustained_pressure_of_gains_psi(gains_psi_per_v: Sequence[float]) -> float:
    """The weakest of these DC gains (psi/V) at the supply, psi."""
    return min(gains_psi_per_v) * SUPPLY_V


def sustained_pressures_kpa(design: Design) -> dict[str, float]:
    """Each joint's largest sustained pouch pressure, kPa: its identified A_p diagonal (the
    identified pumps' DC gains) where it has one, else :data:`DEFAULT_PUMP_GAIN_PSI_PER_V`."""
    out = {}
    for joint in design.joints:
        pump = joint.identified.pump if joint.identified is not None else None
        gains = [pump.a_p_psi_per_v[0][0], pump.a_p_psi_per_v[1][1]] if pump is not None else [DEFAULT_PUMP_GAIN_PSI_PER_V]
        out[joint.name] = sustained_pressure_of_gains_psi(gains) * KPA_PER_PSI
    return out
