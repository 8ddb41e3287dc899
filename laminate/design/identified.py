"""A joint's ``identified:`` block: values measured on the hardware (by hand, or by
``laminate identify --write``), each one overriding what the pouch geometry predicts.

The actuator values (docs/model.md §2), the sensor lines of eq (8) (§3) and the pump map of eq (7)
with the pump-channel dynamics (§5) are read by both simulators, ``laminate emulate`` and
``laminate run`` alike (``kinematics.sim.design_plant``, docs/model.md §8). Pressures in psi, as in
the thesis's identified maps.
"""

from __future__ import annotations

from pydantic import Field, model_validator

from laminate.design.stack import Strict

# A fitted value outside these is a broken fit or a typo, not a joint.
MAX_SENSOR_SLOPE_V_PER_RAD = 100.0
MAX_PUMP_GAIN_PSI_PER_V = 10.0


class IdentifiedJoint(Strict):
    """The lumped joint model's values (docs/model.md §2)."""

    c_k0_nm_per_rad_psi: float | None = Field(default=None, gt=0, description="top pouch pressure-to-stiffness, N m/(rad psi)")
    c_k1_nm_per_rad_psi: float | None = Field(default=None, gt=0, description="bottom pouch pressure-to-stiffness, N m/(rad psi)")
    c_b0_nms_per_rad_psi: float | None = Field(default=None, ge=0, description="top pouch pressure-to-damping, N m s/(rad psi)")
    c_b1_nms_per_rad_psi: float | None = Field(default=None, ge=0,
                                               description="bottom pouch pressure-to-damping, N m s/(rad psi)")
    theta_min_deg: float | None = Field(default=None, ge=-180, le=180,
                                        description="rest angle of the bottom pouch's spring (most negative angle), degrees")
    theta_max_deg: float | None = Field(default=None, ge=-180, le=180,
                                        description="rest angle of the top pouch's spring (most positive angle), degrees")
    inertia_kg_m2: float | None = Field(default=None, gt=0, description="driven-link inertia about the joint axis, kg m^2")

    @model_validator(mode="after")
    def _limits_ordered(self) -> IdentifiedJoint:
        if self.theta_min_deg is not None and self.theta_max_deg is not None and self.theta_min_deg >= self.theta_max_deg:
            raise ValueError("theta_min_deg must be less than theta_max_deg")
        return self


class IdentifiedSensors(Strict):
    """The two sensor lines of eq (8), each in its dominant (extension) regime, and the variance
    of each sensor about its line (noise and hysteresis, thesis 3.2)."""

    ct1_v_per_rad: float = Field(lt=0, ge=-MAX_SENSOR_SLOPE_V_PER_RAD,
                                 description="top sensor slope in extension (negative angles), V/rad")
    ct2_v: float = Field(ge=-50, le=50, description="top sensor line's value at 0 rad, V")
    cb1_v_per_rad: float = Field(gt=0, le=MAX_SENSOR_SLOPE_V_PER_RAD,
                                 description="bottom sensor slope in extension (positive angles), V/rad")
    cb2_v: float = Field(ge=-50, le=50, description="bottom sensor line's value at 0 rad, V")
    s_v0_v2: float = Field(ge=0, le=100, description="variance of the top sensor about its line, V^2")
    s_v1_v2: float = Field(ge=0, le=100, description="variance of the bottom sensor about its line, V^2")


class IdentifiedPump(Strict):
    """The joint's two pump-channels: the steady-state map (7) and the dynamics of (18)-(21)."""

    a_p_psi_per_v: tuple[tuple[float, float], tuple[float, float]] = Field(
        description="steady-state pouch pressures per pump volt "
                    "[[top from top, top from bottom], [bottom from top, bottom from bottom]], psi/V"
    )
    natural_frequency_rad_s: float | None = Field(default=None, gt=0, le=1e4, description="pump's second-order mode, rad/s")
    damping_ratio: float | None = Field(default=None, gt=0, le=100, description="pump's damping ratio")

    @model_validator(mode="after")
    def _map_drives(self) -> IdentifiedPump:
        (a00, a01), (a10, a11) = self.a_p_psi_per_v
        if not (0 < a00 <= MAX_PUMP_GAIN_PSI_PER_V and 0 < a11 <= MAX_PUMP_GAIN_PSI_PER_V):
            raise ValueError("each pump must raise its own pouch's pressure: the diagonal of a_p_psi_per_v must lie in "
                             f"(0, {MAX_PUMP_GAIN_PSI_PER_V:g}] psi/V")
        if abs(a00 * a11 - a01 * a10) < 1e-9:
            raise ValueError("a_p_psi_per_v is singular: the controllers invert it (eq 17)")
        return self


class Identified(IdentifiedJoint):
    """Actuator values identified on hardware; each one given overrides what geometry predicts."""

    sensors: IdentifiedSensors | None = Field(default=None, description="the joint's sensor lines, eq (8)")
    pump: IdentifiedPump | None = Field(default=None, description="the joint's pump-channels, eqs (7), (18)-(21)")
