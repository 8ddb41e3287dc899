"""The chapter 5 control law (thesis 5.3, docs/model.md §5) as kernels: the one implementation
that the single-joint controller (:class:`kinematics.control.controllers.HierarchicalController`)
and every joint of the controller bank (:mod:`kinematics.control.bank`) run.

- :func:`pressure_pid_step`: the low-level loop of one pump-channel, pressure error (psi) to
  voltage (V): ``V = V_ff + kp e + int(ki e) - kd d(P_meas)/dt`` with a first-order filter on
  the derivative and conditional integration (no integration further into saturation).
- :func:`high_level_step`: (24)-(26), ``P_des = P_ff + G_p e + G_d e' + G_i int(e)``, each
  ``G = [[k_theta, k_k], [-k_theta, k_k]]``, ``e = x_des - [theta, k_eff]``, clipped to
  ``[0, p_max]`` by scaling both pressures together (keeps the angle (5), gives up stiffness);
  the integrators hold while a pump saturates or the demand is clipped.
- :func:`hierarchical_step`: both, one joint, one control period.

Gains and state are flat float arrays laid out by the index constants below (state starts as
:func:`new_high_state` / :func:`new_pid_state`: NaN marks "no previous sample"). Pressures psi.
"""

from __future__ import annotations

import math

import numpy as np

from kinematics.plant.compiled import kernel
from kinematics.plant.pump import V_MAX_V, V_MIN_V, saturate_voltage

# high-level gains: psi/rad, psi/(rad s), psi s/rad, then the same per (N m/rad); the two filter
# coefficients dt/(tf + dt) (1: no filter); the demand ceiling, psi
(G_KP_TH, G_KI_TH, G_KD_TH, G_KP_K, G_KI_K, G_KD_K, G_ALPHA_D, G_ALPHA_TH, G_P_MAX) = range(9)
N_HIGH_GAINS = 9
# low-level gains: V/psi feedforward, V/psi, V/(psi s), V s/psi, derivative filter coefficient
(L_FF, L_KP, L_KI, L_KD, L_ALPHA) = range(5)
N_PID_GAINS = 5
# high-level state: integrals of the errors, filtered error rates, previous errors, filtered angle,
# whether the last demand was clipped (0/1)
(S_INT_TH, S_INT_K, S_DE_TH, S_DE_K, S_PREV_TH, S_PREV_K, S_THETA_FILT, S_CLIPPED) = range(8)
N_HIGH_STATE = 8
# low-level state: integral (V), filtered measurement rate (psi/s), previous measurement (psi),
# whether the output saturated (0/1)
(Q_INT, Q_DERIV, Q_PREV, Q_SAT) = range(4)
N_PID_STATE = 4


def filter_coefficient(time_constant_s: float, dt_s: float) -> float:
    """dt / (tf + dt) of a first-order filter sampled every ``dt_s`` (1: no filter)."""
    return dt_s / (time_constant_s + dt_s) if time_constant_s > 0 else 1.0


def new_high_state() -> np.ndarray:
    s = np.zeros(N_HIGH_STATE)
    s[S_PREV_TH] = s[S_PREV_K] = s[S_THETA_FILT] = math.nan
    return s


def new_pid_state() -> np.ndarray:
    s = np.zeros(N_PID_STATE)
    s[Q_PREV] = math.nan
    return s


@kernel
def pressure_pid_step(g: np.ndarray, s: np.ndarray, dt_s: float, p_des_psi: float, p_meas_psi: float, v_base_v: float,
                      p_ref_psi: float) -> float:  # pragma: no cover - compiled
    """One step of the low-level loop: the voltage (V, saturated to [0, 12] V). The feedforward is
    ``v_base_v + ff (p_des - p_ref_psi)``: the static inverse of the channel's DC gain with both
    zero, a planned voltage about a planned pressure otherwise (the preview controller)."""
    e = p_des_psi - p_meas_psi
    if s[Q_PREV] == s[Q_PREV]:  # not NaN: have a previous sample
        raw = (p_meas_psi - s[Q_PREV]) / dt_s
        s[Q_DERIV] += g[L_ALPHA] * (raw - s[Q_DERIV])
    s[Q_PREV] = p_meas_psi
    ff = v_base_v + g[L_FF] * (p_des_psi - p_ref_psi)
    v_unsat = ff + g[L_KP] * e + s[Q_INT] - g[L_KD] * s[Q_DERIV]
    v = saturate_voltage(v_unsat)
    s[Q_SAT] = 1.0 if v != v_unsat else 0.0
    if not ((v_unsat > V_MAX_V and e > 0.0) or (v_unsat < V_MIN_V and e < 0.0)):
        s[Q_INT] += g[L_KI] * e * dt_s
    return v


@kernel
def high_level_step(g: np.ndarray, s: np.ndarray, dt_s: float, theta_des_rad: float, k_des_nm_per_rad: float,
                    theta_meas_rad: float, k_eff_nm_per_rad: float, p0_ff_psi: float, p1_ff_psi: float,
                    low_saturated: bool) -> tuple[float, float]:  # pragma: no cover - compiled
    """(24)-(26) for one joint: the pressure demand (psi), clipped to [0, p_max]. ``k_eff`` is
    c0 P0 + c1 P1 of the measured pressures, ``p_ff`` the feedforward (22)-(23) or a planned one,
    ``low_saturated`` whether a pump saturated on the last step (holds the integrators)."""
    if s[S_THETA_FILT] != s[S_THETA_FILT]:
        s[S_THETA_FILT] = theta_meas_rad
    else:
        s[S_THETA_FILT] += g[G_ALPHA_TH] * (theta_meas_rad - s[S_THETA_FILT])
    e_th = theta_des_rad - s[S_THETA_FILT]
    e_k = k_des_nm_per_rad - k_eff_nm_per_rad
    if s[S_PREV_TH] == s[S_PREV_TH]:
        a = g[G_ALPHA_D]
        s[S_DE_TH] += a * ((e_th - s[S_PREV_TH]) / dt_s - s[S_DE_TH])
        s[S_DE_K] += a * ((e_k - s[S_PREV_K]) / dt_s - s[S_DE_K])
    s[S_PREV_TH] = e_th
    s[S_PREV_K] = e_k
    if not (low_saturated or s[S_CLIPPED] > 0.5):
        s[S_INT_TH] += e_th * dt_s
        s[S_INT_K] += e_k * dt_s
    u_th = g[G_KP_TH] * e_th + g[G_KD_TH] * s[S_DE_TH] + g[G_KI_TH] * s[S_INT_TH]
    u_k = g[G_KP_K] * e_k + g[G_KD_K] * s[S_DE_K] + g[G_KI_K] * s[S_INT_K]
    p0 = p0_ff_psi
    p1 = p1_ff_psi
    p0 += u_th + u_k  # G e with G = [[k_theta, k_k], [-k_theta, k_k]] (25)
    p1 += -u_th + u_k
    p_max = g[G_P_MAX]
    clipped = p0 < 0.0 or p1 < 0.0
    p0 = 0.0 if p0 < 0.0 else p0
    p1 = 0.0 if p1 < 0.0 else p1
    top = p0 if p0 > p1 else p1
    if top > p_max:
        clipped = True
        # scale both down together: keeps P0/P1, hence the equilibrium angle (5), and gives up
        # stiffness, the quantity the pumps cannot reach
        scale = p_max / top
        p0 *= scale
        p1 *= scale
    s[S_CLIPPED] = 1.0 if clipped else 0.0
    return p0, p1


@kernel
def hierarchical_step(g: np.ndarray, g_low0: np.ndarray, g_low1: np.ndarray, s: np.ndarray, s_low0: np.ndarray,
                      s_low1: np.ndarray, dt_s: float, theta_des_rad: float, k_des_nm_per_rad: float,
                      theta_meas_rad: float, p0_meas_psi: float, p1_meas_psi: float, c0_nm_per_rad_psi: float,
                      c1_nm_per_rad_psi: float, p0_ff_psi: float, p1_ff_psi: float, v0_base_v: float, v1_base_v: float,
                      p0_ref_psi: float,
                      p1_ref_psi: float) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """One control period of the chapter 5 controller of one joint: (pump voltages V, pressure
    demand psi) as (v0, v1, d0, d1). Feedforward pressures and voltages as in
    :func:`high_level_step` and :func:`pressure_pid_step`."""
    k_eff = c0_nm_per_rad_psi * p0_meas_psi + c1_nm_per_rad_psi * p1_meas_psi
    saturated = s_low0[Q_SAT] > 0.5 or s_low1[Q_SAT] > 0.5
    d0, d1 = high_level_step(g, s, dt_s, theta_des_rad, k_des_nm_per_rad, theta_meas_rad, k_eff, p0_ff_psi, p1_ff_psi,
                             saturated)
    v0 = pressure_pid_step(g_low0, s_low0, dt_s, d0, p0_meas_psi, v0_base_v, p0_ref_psi)
    v1 = pressure_pid_step(g_low1, s_low1, dt_s, d1, p1_meas_psi, v1_base_v, p1_ref_psi)
    return v0, v1, d0, d1
