"""Gains of the model-based controller from each joint's own plant (docs/model.md §5, §8).

Two loops per joint, designed one inside the other and checked together:

1. **Pressure loop** (one per pump-channel): a PI from pressure error to voltage around the
   static feedforward ``V_ff = P_des / (DC gain)``. The plant is the linear pump-channel of
   (18)-(21), ``G_p(s) = P/V``, sampled at the control rate, which adds
   :data:`LOOP_DELAY_SAMPLES` of delay. Loop shaping: the PI zero sits at
   :data:`PI_ZERO_FRACTION` of the crossover, and the crossover is the highest frequency at which
   the loop keeps :data:`PRESSURE_PHASE_MARGIN_DEG` of phase margin; the gain then puts the
   crossover there.
2. **Angle loop** (one per joint): a torque command from the angle error, ``tau_fb = kp e +
   ki int(e) + kd (omega_des - omega_hat)``, applied through the pouch pressures without changing
   the joint's stiffness (:func:`kinematics.plant.pouch.torque_stiffness_pressures`), on the
   linearised joint (4) ``J s^2 + b s + k`` with ``J`` the link inertia about the axis from the
   chain (``pin.crba`` at the working configuration), ``k`` the commanded stiffness (the pouch
   springs are part of the plant) and ``b`` the pouch and hinge damping there. Pole placement:
   the closed loop ``J s^3 + (b + kd) s^2 + (k + kp) s + ki`` gets a dominant pair at
   ``omega_b`` with damping :data:`ANGLE_DAMPING_RATIO` and a third real pole at the plant's own
   damping pole ``b/J - 2 zeta omega_b`` when that is faster than
   :data:`THIRD_POLE_MIN_RATIO` ``omega_b`` (then no derivative gain is needed: the pouch damping
   gives it), else there. ``omega_b`` is the pressure loop's crossover over
   :data:`ANGLE_BANDWIDTH_SEPARATION`, the same for every design, unless the torque that
   placement asks per radian of error is more than the pouches have (:data:`AUTHORITY_ERROR_RAD`),
   when ``omega_b`` is lowered until it is not: what changes from design to design is mostly the
   gains. Gains are never negative: where the pouch spring alone is
   stiffer than the placement asks, ``kp`` is 0 and the achieved poles are reported as they are.

Both loops are then analysed on the full models (pump-channel, sampling delay, the closed
pressure loop inside the angle loop): crossover, phase and gain margins and the closed-loop
-3 dB bandwidth, reported per joint. Pressures in psi, torques N m, angles rad.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from kinematics.plant.pump import PumpChannelParams, continuous_matrices, dc_gain_psi_per_v

# Phase margin the pressure loop keeps at its crossover, deg: the usual robust choice (overshoot
# of a few per cent on a step of demand).
PRESSURE_PHASE_MARGIN_DEG = 60.0
# The PI zero at this fraction of the crossover: it costs atan(0.2) = 11 deg of phase there.
PI_ZERO_FRACTION = 0.2
# The sampled loop's delay, control periods: half a period of zero-order hold plus one period
# between reading the pressure and the voltage acting.
LOOP_DELAY_SAMPLES = 1.5
# The angle loop's dominant poles sit this many times below the pressure loop's crossover, so the
# pressure loop costs it under 10 deg of phase: time-scale separation of the cascade.
ANGLE_BANDWIDTH_SEPARATION = 12.0
ANGLE_DAMPING_RATIO = 0.7
THIRD_POLE_MIN_RATIO = 2.0
# Torque authority: an angle error of this much may ask for at most the torque the joint's pouches
# can add to either side at mid-range (half of c p_max (theta_max - theta_min)); a heavier link
# gets its poles placed lower rather than gains that saturate the pumps at every noisy sample.
AUTHORITY_ERROR_RAD = 0.3
# Frequencies over which the loops are analysed, rad/s.
ANALYSIS_GRID_RAD_S = np.logspace(-2.0, 4.0, 3000)


@dataclass(frozen=True)
class LoopReport:
    """Margins and bandwidth of one loop, from its frequency response."""

    crossover_hz: float | None
    """open-loop gain crossover; None when the loop gain never reaches 1 (the plant alone is
    faster than asked: the pouch springs hold the joint and the feedback only trims)"""
    phase_margin_deg: float | None
    gain_margin_db: float
    """inf when the phase never reaches -180 deg below the analysis grid's top"""
    bandwidth_hz: float
    """closed-loop -3 dB bandwidth: of demand to pressure (pressure loop), of the complementary
    sensitivity L / (1 + L) (angle loop)"""


@dataclass(frozen=True)
class PressureLoopGains:
    """PI of one pump-channel around the static feedforward."""

    kp_v_per_psi: float
    ki_v_per_psi_s: float
    ff_v_per_psi: float
    report: LoopReport


@dataclass(frozen=True)
class AngleLoopGains:
    """Torque feedback of one joint and the plant it was placed on."""

    kp_nm_per_rad: float
    ki_nm_per_rad_s: float
    kd_nms_per_rad: float
    target_bandwidth_hz: float
    """where the dominant poles were placed, omega_b / (2 pi)"""
    bandwidth_limit: str
    """what set it: the pressure loop separation or the torque authority"""
    inertia_kg_m2: float
    stiffness_nm_per_rad: float
    damping_nms_per_rad: float
    poles_rad_s: tuple[complex, ...]
    """achieved closed-loop poles of the pole-placement model"""
    report: LoopReport

    def as_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["poles_rad_s"] = [[float(p.real), float(p.imag)] for p in self.poles_rad_s]
        return out


def pump_response(pump: PumpChannelParams, omega_rad_s: np.ndarray) -> np.ndarray:
    """Voltage-to-pouch-pressure frequency response of (21) at ``omega_rad_s``, psi/V."""
    a, b = continuous_matrices(pump)
    s = 1j * np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    systems = s[:, None, None] * np.eye(3)[None] - a[None]
    return np.linalg.solve(systems, np.broadcast_to(b.astype(complex)[:, None], (s.size, 3, 1)))[:, 2, 0]


def _delay(omega_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
    return np.exp(-1j * omega_rad_s * LOOP_DELAY_SAMPLES * dt_s)


def loop_report(open_loop: np.ndarray, closed_loop: np.ndarray, omega_rad_s: np.ndarray = ANALYSIS_GRID_RAD_S) -> LoopReport:
    """Margins of an open loop and the -3 dB bandwidth of a closed-loop response (the first
    frequency, past where it first reaches -3 dB, at which it falls below), sampled on ``omega``."""
    mag = np.abs(open_loop)
    phase = np.degrees(np.unwrap(np.angle(open_loop)))
    above = np.nonzero(mag >= 1.0)[0]
    i = int(above[-1]) if above.size else 0
    crossover = float(omega_rad_s[i]) if above.size else None
    margin = float(180.0 + phase[i]) if above.size else None
    # the phase crossover above the gain crossover (a lightly damped link can dip below -180 deg
    # well inside the loop's bandwidth, where the gain is large: that is not a margin)
    below = np.nonzero(phase[i:] <= -180.0)[0]
    gain_margin = float(-20.0 * np.log10(mag[i + below[0]])) if below.size else math.inf
    low = np.abs(closed_loop) < 1.0 / math.sqrt(2.0)
    start = int(np.argmax(np.abs(closed_loop) >= 1.0 / math.sqrt(2.0)))
    after = np.nonzero(low[start:])[0]
    bandwidth = float(omega_rad_s[start + after[0]]) if after.size else float(omega_rad_s[-1])
    hz = 1.0 / (2.0 * math.pi)
    return LoopReport(None if crossover is None else crossover * hz, margin, gain_margin, bandwidth * hz)


def design_pressure_loop(pump: PumpChannelParams, dt_s: float) -> PressureLoopGains:
    """The PI of one pump-channel by the loop shaping of the module docstring."""
    w = ANALYSIS_GRID_RAD_S
    g = pump_response(pump, w) * _delay(w, dt_s)
    pi_shape = 1.0 + PI_ZERO_FRACTION / 1j  # (1 + w_z / (j w)) with w_z = fraction x w
    phase = np.degrees(np.unwrap(np.angle(g * pi_shape)))
    ok = np.nonzero(phase >= -180.0 + PRESSURE_PHASE_MARGIN_DEG)[0]
    i = int(ok[-1])
    kp = 1.0 / float(np.abs(g[i] * pi_shape))
    ki = kp * PI_ZERO_FRACTION * float(w[i])
    ff = 1.0 / dc_gain_psi_per_v(pump)
    controller = kp + ki / (1j * w)
    open_loop = controller * g
    closed = g * (ff + controller) / (1.0 + open_loop)
    return PressureLoopGains(kp, ki, ff, loop_report(open_loop, closed, w))


def pressure_closed_loop(pump: PumpChannelParams, gains: PressureLoopGains, dt_s: float,
                         omega_rad_s: np.ndarray = ANALYSIS_GRID_RAD_S) -> np.ndarray:
    """Demand-to-pressure response of the closed pressure loop, feedforward included."""
    g = pump_response(pump, omega_rad_s) * _delay(omega_rad_s, dt_s)
    controller = gains.kp_v_per_psi + gains.ki_v_per_psi_s / (1j * omega_rad_s)
    return g * (gains.ff_v_per_psi + controller) / (1.0 + controller * g)


def place_angle_poles(inertia_kg_m2: float, stiffness_nm_per_rad: float, damping_nms_per_rad: float,
                      bandwidth_rad_s: float) -> tuple[float, float, float]:
    """(kp N m/rad, ki N m/(rad s), kd N m s/rad) placing the poles of the module docstring."""
    j, k, b, w, z = inertia_kg_m2, stiffness_nm_per_rad, damping_nms_per_rad, bandwidth_rad_s, ANGLE_DAMPING_RATIO
    third = max(b / j - 2.0 * z * w, THIRD_POLE_MIN_RATIO * w)
    # J (s^2 + 2 z w s + w^2)(s + p3) = J s^3 + (b + kd) s^2 + (k + kp) s + ki
    kd = max(j * (third + 2.0 * z * w) - b, 0.0)
    kp = max(j * (w * w + 2.0 * z * w * third) - k, 0.0)
    ki = j * w * w * third
    return kp, ki, kd


def angle_bandwidth_rad_s(inertia_kg_m2: float, stiffness_nm_per_rad: float, damping_nms_per_rad: float,
                          torque_range_nm: float, pressure: PressureLoopGains) -> tuple[float, str]:
    """(omega_b rad/s, what set it): the pressure loop's crossover over
    :data:`ANGLE_BANDWIDTH_SEPARATION`, lowered until ``kp`` respects the torque authority
    (:data:`AUTHORITY_ERROR_RAD`; ``torque_range_nm`` is what the pouches add to either side)."""
    crossover_hz = pressure.report.crossover_hz
    assert crossover_hz is not None, "the pressure PI's gain is set to cross over (design_pressure_loop)"
    fastest = 2.0 * math.pi * crossover_hz / ANGLE_BANDWIDTH_SEPARATION
    kp_max = torque_range_nm / AUTHORITY_ERROR_RAD
    if place_angle_poles(inertia_kg_m2, stiffness_nm_per_rad, damping_nms_per_rad, fastest)[0] <= kp_max:
        return fastest, "pressure loop separation"
    lo, hi = 0.0, fastest  # kp grows with omega_b: bisect for kp = kp_max
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        kp = place_angle_poles(inertia_kg_m2, stiffness_nm_per_rad, damping_nms_per_rad, mid)[0]
        lo, hi = (mid, hi) if kp <= kp_max else (lo, mid)
    return lo, "torque authority"


def design_angle_loop(inertia_kg_m2: float, stiffness_nm_per_rad: float, damping_nms_per_rad: float,
                      pump: PumpChannelParams, pressure: PressureLoopGains, dt_s: float,
                      torque_range_nm: float = math.inf) -> AngleLoopGains:
    """The angle loop of one joint, placed and then analysed with the pressure loop inside it."""
    omega_b, limit = angle_bandwidth_rad_s(inertia_kg_m2, stiffness_nm_per_rad, damping_nms_per_rad, torque_range_nm,
                                           pressure)
    kp, ki, kd = place_angle_poles(inertia_kg_m2, stiffness_nm_per_rad, damping_nms_per_rad, omega_b)
    j, k, b = inertia_kg_m2, stiffness_nm_per_rad, damping_nms_per_rad
    poles = tuple(complex(p) for p in np.roots([j, b + kd, k + kp, ki]))
    w = ANALYSIS_GRID_RAD_S
    s = 1j * w
    t_p = pressure_closed_loop(pump, pressure, dt_s, w)
    link = 1.0 / (j * s * s + b * s + k)
    controller = kp + ki / s + kd * s
    open_loop = controller * t_p * link * _delay(w, dt_s)
    # theta / theta_des: the springs' rest angle and the feedback both go through the pressures
    return AngleLoopGains(kp, ki, kd, omega_b / (2.0 * math.pi), limit, j, k, b, poles,
                          loop_report(open_loop, open_loop / (1.0 + open_loop), w))
