"""Beyond the thesis: a preview controller that inverts the plant on the known reference (the
voltage-limited floor it is measured against is :mod:`kinematics.sim.floor`).

Units as in :mod:`kinematics.plant.pouch` (SI, pressure in psi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinematics.control import hierarchical as law
from kinematics.control.controllers import HierarchicalController, HierarchicalGains, PressurePIDGains
from kinematics.control.reference import Reference
from kinematics.plant.pouch import TABLE2_JOINT, JointParams, stiffness_angle_feedforward
from kinematics.plant.pump import TABLE2_PUMP, PumpChannelParams

# --- preview inverse-dynamics feedforward ---------------------------------------------------


def smooth_reference(values: np.ndarray, dt_s: float, sigma_s: float) -> np.ndarray:
    """Zero-phase Gaussian smoothing (s.d. ``sigma_s``) of a sampled reference.

    Non-causal on purpose: the reference is known ahead (preview). The ends are padded by odd
    reflection (``2 x[0] - x[i]``), which continues the reference's slope instead of kinking
    it. ``sigma_s = 0`` returns a copy.
    """
    x = np.asarray(values, dtype=float)
    if sigma_s <= 0 or x.size < 3:
        return x.copy()
    half = min(math.ceil(4.0 * sigma_s / dt_s), x.size - 1)
    u = np.arange(-half, half + 1) * dt_s
    kern = np.exp(-0.5 * (u / sigma_s) ** 2)
    kern /= kern.sum()
    head = 2.0 * x[0] - x[half:0:-1]
    tail = 2.0 * x[-1] - x[-2 : -half - 2 : -1]
    padded = np.concatenate([head, x, tail])
    return np.convolve(padded, kern, mode="valid")


def transition_weight(t_s: np.ndarray, time_constant_s: float) -> np.ndarray:
    """phi(t) = (1 + u + u^2/2 + u^3/6) e^{-u}, u = t/tau: 1 at t = 0 with three zero
    derivatives, decaying to 0 (the complement of a 4-pole critically damped step response)."""
    u = np.asarray(t_s, dtype=float) / time_constant_s
    return (1.0 + u + u * u / 2.0 + u**3 / 6.0) * np.exp(-u)


@dataclass(frozen=True)
class InverseFeedforward:
    """The plant inverted along a reference: pressures and voltages that track it exactly."""

    t_s: np.ndarray
    theta_rad: np.ndarray  # smoothed reference actually targeted
    k_nm_per_rad: np.ndarray
    theta_eq_rad: np.ndarray  # equilibrium angle that makes the link follow theta (inertia, damping)
    pressure_psi: np.ndarray  # (N, 2) pouch pressures, from (22)-(23) at theta_eq
    voltage_v: np.ndarray  # (N, 2) unsaturated voltages over [t_k, t_k+1) reproducing the pressures


def inverse_feedforward(
    reference: Reference,
    joint: JointParams = TABLE2_JOINT,
    pumps: tuple[PumpChannelParams, PumpChannelParams] = (TABLE2_PUMP, TABLE2_PUMP),
    smoothing_s: float = 0.0,
    start: tuple[float, float] | None = None,
    transition_s: float = 0.03,
) -> InverseFeedforward:
    """Invert joint (4) and each pump-channel (21) along the (smoothed) reference.

    ``start = (theta0_rad, k0_nm_per_rad)`` is the plant's initial state, at rest: the targeted
    trajectory then blends from it onto the reference, ``x(t) = x0 + (x_des(t) - x0)(1 - phi(t))``
    with :func:`transition_weight` of time constant ``transition_s``, so it starts at ``x0`` with
    zero rate, acceleration and jerk — the state the plant is in. Without it the plan assumes the
    plant is already on the reference (a step cannot be followed with bounded voltages, and a sine
    starting with a non-zero rate kicks the lightly damped link).

    1. Link: J th'' + b th' = -k (th - th_eq) gives th_eq = th + (J th'' + b th') / k.
    2. Pressures: (22)-(23) at (th_eq, k) — exact for the equilibrium, hence for the link.
    3. Channel (19)-(20): tau_m = (P + R_f C_f P') / k_p.
    4. Pump (18): w' = (tau_m - b_m w) / J_m is stable, integrated forward (exact for
       piecewise-linear tau_m); V = (L_m tau_m' + R_m tau_m + K_t K_v w) / K_t.

    The pump-channel's only zero (-b_m/J_m) is in the left half-plane, so this inverse is
    causal and stable given the reference's derivatives, which preview supplies.
    """
    dt = reference.dt_s
    th = smooth_reference(reference.theta_rad, dt, smoothing_s)
    k = smooth_reference(reference.k_nm_per_rad, dt, smoothing_s)
    if start is not None:
        phi = transition_weight(reference.t_s - reference.t_s[0], transition_s)
        th = start[0] + (th - start[0]) * (1.0 - phi)
        k = start[1] + (k - start[1]) * (1.0 - phi)
    k = np.maximum(k, 1e-6)
    d1 = np.gradient(th, dt)
    d2 = np.gradient(d1, dt)
    p0, p1 = stiffness_angle_feedforward(joint, th, k)
    b = joint.c_b0_nms_per_rad_psi * p0 + joint.c_b1_nms_per_rad_psi * p1
    th_eq = th + (joint.inertia_kg_m2 * d2 + b * d1) / k
    th_eq = np.clip(th_eq, joint.theta_min_rad, joint.theta_max_rad)
    p = np.empty((th.size, 2))
    p_eq = stiffness_angle_feedforward(joint, th_eq, k)
    p[:, 0] = np.maximum(p_eq[0], 0.0)
    p[:, 1] = np.maximum(p_eq[1], 0.0)
    v = np.empty_like(p)
    for c, pump in enumerate(pumps):
        pc = p[:, c]
        tau = (pc + pump.channel_time_constant_s * np.gradient(pc, dt)) / pump.k_p_psi_per_nm
        a = math.exp(-pump.b_m_nms_per_rad * dt / pump.J_m_kg_m2)
        gain = (1.0 - a) / pump.b_m_nms_per_rad if pump.b_m_nms_per_rad > 0 else dt / pump.J_m_kg_m2
        w0 = tau[0] / pump.b_m_nms_per_rad if pump.b_m_nms_per_rad > 0 else 0.0
        # w[i] = a w[i-1] + gain (tau[i-1] + tau[i]) / 2, from the steady state w0
        w = np.empty_like(tau)
        w[0] = w0
        if tau.size > 1:
            import scipy.signal  # 0.5-1 s to import: only a preview run pays it

            zi = np.array([a * w0 + 0.5 * gain * tau[0]])
            w[1:], _ = scipy.signal.lfilter([0.5 * gain, 0.5 * gain], [1.0, -a], tau[1:], zi=zi)
        vc = ((pump.L_m_h * np.gradient(tau, dt) + pump.R_m_ohm * tau + pump.K_t_nm_per_a * pump.K_v_v_s_per_rad * w)
              / pump.K_t_nm_per_a)
        # the voltage is held over [t_k, t_k+1): use its mid-interval value
        v[:-1, c] = 0.5 * (vc[:-1] + vc[1:])
        v[-1, c] = vc[-1]
    return InverseFeedforward(reference.t_s.copy(), th, k, th_eq, p, v)


class PreviewInverseController:
    """Chapter 5's feedback around an exact model inverse computed on the known reference.

    ``P_des = P*(t) + G_p e + G_d e' + G_i int(e)`` (same high-level law and gains as the
    chapter 5 controller) and ``V = V*(t) + V_ff,static (P_des - P*) + PID(P_des - P)``, where
    ``P*, V*`` come from :func:`inverse_feedforward`: the pressures and voltages under which the
    model tracks the reference exactly. Feedback only corrects what the model gets wrong, so the
    pump's lag no longer shows up as tracking error. Voltages saturate at [0, 12] V.
    """

    __slots__ = ("dt_s", "ff", "hl", "low", "pressure_demand_psi", "_p", "_v", "_th", "_k", "_n")

    def __init__(
        self,
        reference: Reference,
        joint: JointParams = TABLE2_JOINT,
        pumps: tuple[PumpChannelParams, PumpChannelParams] = (TABLE2_PUMP, TABLE2_PUMP),
        gains: HierarchicalGains = HierarchicalGains(),
        low_level: tuple[PressurePIDGains, PressurePIDGains] = (PressurePIDGains(), PressurePIDGains()),
        smoothing_s: float = 0.0,
        start: tuple[float, float] | None = None,
        transition_s: float = 0.03,
        dt_s: float = 1e-3,
    ) -> None:
        if abs(reference.dt_s - dt_s) > 1e-12:
            raise ValueError("reference must be sampled at the control period")
        self.dt_s = dt_s
        self.ff = inverse_feedforward(reference, joint, pumps, smoothing_s, start, transition_s)
        self.hl = HierarchicalController(joint, gains, low_level, dt_s)
        self.low = self.hl.low
        self._p = self.ff.pressure_psi.tolist()
        self._v = self.ff.voltage_v.tolist()
        self._th = self.ff.theta_rad.tolist()
        self._k = self.ff.k_nm_per_rad.tolist()
        self._n = len(self._p)
        self.pressure_demand_psi = (math.nan, math.nan)

    def reset(self) -> None:
        self.hl.reset()
        self.pressure_demand_psi = (math.nan, math.nan)

    def step(self, t_s: float, theta_des_rad: float, k_des_nm_per_rad: float,
             theta_meas_rad: float, p0_meas_psi: float, p1_meas_psi: float) -> tuple[float, float]:
        i = int(t_s / self.dt_s + 0.5)
        i = 0 if i < 0 else (self._n - 1 if i >= self._n else i)
        pff, vff = self._p[i], self._v[i]
        hl, j = self.hl, self.hl.joint
        # chapter 5's law about the plan: its pressures as the feedforward, its voltages about them
        v0, v1, d0, d1 = law.hierarchical_step(hl.g, self.low[0].g, self.low[1].g, hl.s, self.low[0].s, self.low[1].s,
                                               self.dt_s, self._th[i], self._k[i], theta_meas_rad, p0_meas_psi,
                                               p1_meas_psi, j.c_k0_nm_per_rad_psi, j.c_k1_nm_per_rad_psi, pff[0], pff[1],
                                               vff[0], vff[1], pff[0], pff[1])
        self.pressure_demand_psi = (d0, d1)
        return v0, v1

    def state(self) -> dict[str, object]:
        return {"high_level": self.hl.state()}
