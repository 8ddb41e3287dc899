"""Decentralised per-joint sensing, estimation and control for a whole chain, as arrays.

Each joint has its own dual sensors, its own Bayes filter (Algorithm 1) fed only by its own
sensors and pressures, and its own hierarchical angle-and-stiffness controller (thesis chapter 5:
feedforward (22)-(23), gains of form (25), one low-level PID per pump-channel with anti-windup).
Nothing is shared between joints except, in the gravity-compensated variant, the model's gravity
torque. The maths is that of :mod:`kinematics.sensors`, :mod:`kinematics.estimation` and
:mod:`kinematics.control` (the tests check that a bank of one joint matches them step by step);
it is written over arrays so one step of a 20-joint chain costs a few numpy calls, not 20
Python objects. Pressures in psi, as everywhere in :mod:`kinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinematics.control import HierarchicalGains, PressurePIDGains
from kinematics.estimation import EstimatorParams
from kinematics.pouch_model import MIN_STIFFNESS_NM_PER_RAD
from kinematics.pump import V_MAX_V, V_MIN_V
from kinematics.sensors import DualSensorParams


@dataclass(frozen=True)
class SensorBank:
    """Sensor coefficients per joint (arrays of length n)."""

    offset0_v: np.ndarray
    ext0_v_per_rad: np.ndarray
    comp0_v_per_rad: np.ndarray
    offset1_v: np.ndarray
    ext1_v_per_rad: np.ndarray
    comp1_v_per_rad: np.ndarray
    noise0_v: np.ndarray
    noise1_v: np.ndarray
    play0_rad: np.ndarray
    play1_rad: np.ndarray

    @classmethod
    def of(cls, sensors: list[DualSensorParams]) -> "SensorBank":
        a = lambda f: np.array([f(s) for s in sensors], dtype=float)  # noqa: E731
        return cls(
            a(lambda s: s.top.offset_v), a(lambda s: s.top.slope_extension_v_per_rad), a(lambda s: s.top.slope_compression_v_per_rad),
            a(lambda s: s.bottom.offset_v), a(lambda s: s.bottom.slope_extension_v_per_rad), a(lambda s: s.bottom.slope_compression_v_per_rad),
            a(lambda s: s.top.noise_std_v), a(lambda s: s.bottom.noise_std_v),
            a(lambda s: s.top.hysteresis_rad), a(lambda s: s.bottom.hysteresis_rad),
        )

    def draw_noise(self, rng: np.random.Generator, steps: int) -> np.ndarray:
        """(steps, 2, n) sensor noise, V, drawn once per run."""
        z = rng.standard_normal((steps, 2, self.offset0_v.size))
        z[:, 0, :] *= self.noise0_v
        z[:, 1, :] *= self.noise1_v
        return z

    def measure(self, h0: np.ndarray, h1: np.ndarray, q: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(new play states h0, h1, Vs0, Vs1) for true angles ``q``; see :func:`sensors.measure`."""
        # np.clip's Python wrapper costs more than the arithmetic on arrays this small
        h0 = np.minimum(np.maximum(h0, q - self.play0_rad), q + self.play0_rad)
        h1 = np.minimum(np.maximum(h1, q - self.play1_rad), q + self.play1_rad)
        vs0 = self.offset0_v - np.where(h0 < 0.0, self.ext0_v_per_rad, self.comp0_v_per_rad) * h0 + noise[0]
        vs1 = self.offset1_v + np.where(h1 > 0.0, self.ext1_v_per_rad, self.comp1_v_per_rad) * h1 + noise[1]
        return h0, h1, vs0, vs1


@dataclass(frozen=True)
class EstimatorBank:
    ct1: np.ndarray
    ct2: np.ndarray
    cb1: np.ndarray
    cb2: np.ndarray
    s_v0: np.ndarray
    s_v1: np.ndarray
    s_w: np.ndarray

    @classmethod
    def of(cls, estimators: list[EstimatorParams]) -> "EstimatorBank":
        a = lambda f: np.array([f(e) for e in estimators], dtype=float)  # noqa: E731
        return cls(a(lambda e: e.ct1_v_per_rad), a(lambda e: e.ct2_v), a(lambda e: e.cb1_v_per_rad), a(lambda e: e.cb2_v),
                   a(lambda e: e.s_v0_v2), a(lambda e: e.s_v1_v2), a(lambda e: e.s_w_rad2))

    def deterministic(self, vs0: np.ndarray, vs1: np.ndarray) -> np.ndarray:
        """Eq (15) per joint, rad."""
        return np.where(vs0 > vs1, (vs0 - self.ct2) / self.ct1, (vs1 - self.cb2) / self.cb1)

    def bayes(self, prediction_rad: np.ndarray, k_eq: np.ndarray, vs0: np.ndarray, vs1: np.ndarray) -> np.ndarray:
        """Algorithm 1 per joint from its predicted angle; eq (15) where no pouch is pressurised."""
        top = vs0 > vs1
        c1 = np.where(top, self.ct1, self.cb1)
        c2 = np.where(top, self.ct2, self.cb2)
        s_v = np.where(top, self.s_v0, self.s_v1)
        gain = self.s_w * c1 / (c1 * c1 * self.s_w + s_v)
        update = prediction_rad + gain * (np.maximum(vs0, vs1) - (c1 * prediction_rad + c2))
        return np.where(k_eq > MIN_STIFFNESS_NM_PER_RAD, update, self.deterministic(vs0, vs1))


class ControllerBank:
    """n hierarchical controllers (each with two low-level PIDs), stepped together."""

    def __init__(self, c_k0: np.ndarray, c_k1: np.ndarray, theta_min: np.ndarray, theta_max: np.ndarray,
                 gains: HierarchicalGains, low: PressurePIDGains, dt_s: float, k_gain_scale: np.ndarray | None = None) -> None:
        n = theta_min.size
        self.c_k0, self.c_k1, self.theta_min, self.theta_max = c_k0, c_k1, theta_min, theta_max
        self.span = theta_max - theta_min
        self.g, self.low, self.dt = gains, low, dt_s
        # stiffness gains are in psi per (N m/rad): a joint with smaller c needs proportionally more
        self.k_scale = np.ones(n) if k_gain_scale is None else k_gain_scale
        tf = gains.derivative_filter_s
        self.alpha_d = dt_s / (tf + dt_s) if tf > 0 else 1.0
        ta = gains.angle_filter_s
        self.alpha_th = dt_s / (ta + dt_s) if ta > 0 else 1.0
        tl = low.derivative_filter_s
        self.alpha_low = dt_s / (tl + dt_s) if tl > 0 else 1.0
        self.int_th = np.zeros(n)
        self.int_k = np.zeros(n)
        self.de_th = np.zeros(n)
        self.de_k = np.zeros(n)
        self.prev_e_th: np.ndarray | None = None
        self.prev_e_k = np.zeros(n)
        self.theta_filt: np.ndarray | None = None
        self.pid_int = np.zeros((2, n))
        self.pid_der = np.zeros((2, n))
        self.pid_prev: np.ndarray | None = None
        self.saturated = np.zeros((2, n), dtype=bool)

    def feedforward(self, theta_des: np.ndarray, k_des: np.ndarray) -> np.ndarray:
        """(22)-(23): (2, n) pouch pressures, psi."""
        return np.stack([
            k_des * (theta_des - self.theta_min) / (self.c_k0 * self.span),
            k_des * (self.theta_max - theta_des) / (self.c_k1 * self.span),
        ])

    def step(self, theta_des: np.ndarray, k_des: np.ndarray, theta_meas: np.ndarray, p_meas: np.ndarray,
             theta_ff: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(voltages (2, n) V, pressure demand (2, n) psi). ``theta_ff`` replaces ``theta_des``
        in the feedforward only (gravity compensation)."""
        g, dt = self.g, self.dt
        if self.theta_filt is None:
            self.theta_filt = theta_meas.copy()
        else:
            self.theta_filt += self.alpha_th * (theta_meas - self.theta_filt)
        k_eff = self.c_k0 * p_meas[0] + self.c_k1 * p_meas[1]
        e_th = theta_des - self.theta_filt
        e_k = k_des - k_eff
        if self.prev_e_th is not None:
            self.de_th += self.alpha_d * ((e_th - self.prev_e_th) / dt - self.de_th)
            self.de_k += self.alpha_d * ((e_k - self.prev_e_k) / dt - self.de_k)
        self.prev_e_th, self.prev_e_k = e_th, e_k
        free = ~(self.saturated[0] | self.saturated[1])
        self.int_th += np.where(free, e_th * dt, 0.0)
        self.int_k += np.where(free, e_k * dt, 0.0)
        u_th = g.kp_theta_psi_per_rad * e_th + g.kd_theta_psi_s_per_rad * self.de_th + g.ki_theta_psi_per_rad_s * self.int_th
        u_k = self.k_scale * (g.kp_k_psi_rad_per_nm * e_k + g.kd_k_psi_s_rad_per_nm * self.de_k + g.ki_k_psi_rad_per_nm_s * self.int_k)
        demand = self.feedforward(theta_des if theta_ff is None else theta_ff, k_des)
        demand[0] += u_th + u_k
        demand[1] += -u_th + u_k
        np.minimum(np.maximum(demand, 0.0, out=demand), g.p_max_psi, out=demand)
        return self._pid(demand, p_meas), demand

    def _pid(self, p_des: np.ndarray, p_meas: np.ndarray) -> np.ndarray:
        low = self.low
        e = p_des - p_meas
        if self.pid_prev is not None:
            self.pid_der += self.alpha_low * ((p_meas - self.pid_prev) / self.dt - self.pid_der)
        self.pid_prev = p_meas.copy()
        v_unsat = low.ff_v_per_psi * p_des + low.kp_v_per_psi * e + self.pid_int - low.kd_v_s_per_psi * self.pid_der
        v = np.minimum(np.maximum(v_unsat, V_MIN_V), V_MAX_V)
        self.saturated = v != v_unsat
        winding = ((v_unsat > V_MAX_V) & (e > 0.0)) | ((v_unsat < V_MIN_V) & (e < 0.0))
        self.pid_int += np.where(winding, 0.0, low.ki_v_per_psi_s * e * self.dt)
        return v
