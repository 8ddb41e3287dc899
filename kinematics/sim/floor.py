"""The voltage-limited floor: the lowest tracking error any controller can reach on the single-joint
model under the [0, 12] V limits, estimated by a constrained optimal-control solve over the
simulator (Gauss-Newton, each step a bounded least-squares problem).

Units as in :mod:`kinematics.plant.pouch` (SI, pressure in psi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import scipy.optimize

from kinematics.control.controllers import VoltageSequenceController
from kinematics.control.reference import Reference
from kinematics.plant.pouch import TABLE2_JOINT, JointParams, joint_step_exact, stiffness_angle_feedforward
from kinematics.plant.pump import TABLE2_PUMP, V_MAX_V, V_MIN_V, PumpChannelParams, dc_gain_psi_per_v, discretize
from kinematics.sim.joint import JointRun, SimConfig, run_metrics, simulate_joint


@dataclass(frozen=True)
class FloorResult:
    """Best tracking found under 0 <= V <= 12 V, and the run that achieves it."""

    voltage_v: np.ndarray  # (M, 2) piecewise-constant voltages
    coarse_dt_s: float
    run: JointRun  # the sequence played on the simulator at its own control period
    rms_angle_error_rad: float
    rms_stiffness_error: float
    t_from_s: float
    stiffness_weight: float
    iterations: int
    history: tuple[float, ...]  # cost after each accepted iteration


def _sensitivity_rows(run: JointRun, joint: JointParams, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-step Jacobians of the joint map x+ = f(x, Pavg) along a run (finite differences)."""
    n = run.t_s.size - 1
    fx = np.empty((n, 2, 2))
    fp = np.empty((n, 2, 2))  # d x+ / d Pavg_c
    th, om, p = run.theta_rad, run.omega_rad_s, run.pressure_psi
    ck0, ck1 = joint.c_k0_nm_per_rad_psi, joint.c_k1_nm_per_rad_psi
    cb0, cb1 = joint.c_b0_nms_per_rad_psi, joint.c_b1_nms_per_rad_psi
    ex, ep = 1e-6, 1e-6
    for j in range(n):
        pa0 = 0.5 * (p[j, 0] + p[j + 1, 0])
        pa1 = 0.5 * (p[j, 1] + p[j + 1, 1])

        def f(t: float, w: float, q0: float, q1: float) -> tuple[float, float]:
            return joint_step_exact(t, w, ck0 * q0, ck1 * q1, cb0 * q0 + cb1 * q1, joint, h)

        a = f(th[j] + ex, om[j], pa0, pa1)
        b = f(th[j] - ex, om[j], pa0, pa1)
        fx[j, :, 0] = [(a[0] - b[0]) / (2 * ex), (a[1] - b[1]) / (2 * ex)]
        a = f(th[j], om[j] + ex, pa0, pa1)
        b = f(th[j], om[j] - ex, pa0, pa1)
        fx[j, :, 1] = [(a[0] - b[0]) / (2 * ex), (a[1] - b[1]) / (2 * ex)]
        a = f(th[j], om[j], pa0 + ep, pa1)
        b = f(th[j], om[j], max(pa0 - ep, 0.0), pa1)
        d = pa0 + ep - max(pa0 - ep, 0.0)
        fp[j, :, 0] = [(a[0] - b[0]) / d, (a[1] - b[1]) / d]
        a = f(th[j], om[j], pa0, pa1 + ep)
        b = f(th[j], om[j], pa0, max(pa1 - ep, 0.0))
        d = pa1 + ep - max(pa1 - ep, 0.0)
        fp[j, :, 1] = [(a[0] - b[0]) / d, (a[1] - b[1]) / d]
    return fx, fp, p


def _pressure_pulse_matrix(pump: PumpChannelParams, h: float, n: int, r: int, m: int) -> np.ndarray:
    """(n+1, m) response of the pouch pressure at t_j = j h to 1 V on coarse interval i."""
    d = discretize(pump, h)
    ad = np.array(d.ad)
    bd = np.array(d.bd)
    g = np.zeros(n + 1)
    x = np.zeros(3)
    for j in range(1, n + 1):
        x = ad @ x + bd * (1.0 if j - 1 < r else 0.0)
        g[j] = x[2]
    out = np.zeros((n + 1, m))
    for i in range(m):
        s = i * r
        out[s:, i] = g[: n + 1 - s]
    return out


# cost (rad^2) below which the floor solve stops: 1e-7 rad RMS, far below anything a sensor or a
# model could resolve; further iterations only chase round-off
FLOOR_COST_RESOLUTION = 1e-14


def voltage_limited_floor(
    reference: Reference,
    config: SimConfig,
    joint: JointParams = TABLE2_JOINT,
    pumps: tuple[PumpChannelParams, PumpChannelParams] = (TABLE2_PUMP, TABLE2_PUMP),
    t_from_s: float = 0.0,
    coarse_dt_s: float = 0.01,
    solve_dt_s: float = 0.002,
    stiffness_weight: float = 1.0,
    iterations: int = 8,
    initial_voltage_v: np.ndarray | None = None,
) -> FloorResult:
    """Lowest ``mean(e_theta^2) + w mean(e_k^2)`` over t >= t_from under 0 <= V <= 12 V.

    Decision variables: both pump voltages, piecewise constant on a ``coarse_dt_s`` grid.
    Gauss-Newton on the plant linearised along the current trajectory (exact for the linear
    pump-channels, first order for the joint), each step a bounded linear least-squares problem
    (``scipy.optimize.lsq_linear``) with Levenberg-Marquardt damping; a step is kept only if the
    nonlinear simulation confirms a lower cost. The model is integrated at ``solve_dt_s``; the
    final sequence is replayed on the simulator at ``config.dt_s`` and that run is reported. A
    local optimum of a non-convex problem: an upper bound on the true floor, in practice tight.
    """
    if coarse_dt_s < solve_dt_s or abs(round(coarse_dt_s / solve_dt_s) * solve_dt_s - coarse_dt_s) > 1e-12:
        raise ValueError("coarse_dt_s must be a multiple of solve_dt_s")
    r = round(coarse_dt_s / solve_dt_s)
    step_ratio = round(solve_dt_s / reference.dt_s)
    if abs(step_ratio * reference.dt_s - solve_dt_s) > 1e-12 or step_ratio < 1:
        raise ValueError("solve_dt_s must be a multiple of the reference step")
    idx = np.arange(0, reference.t_s.size, step_ratio)
    ref = Reference(reference.t_s[idx], reference.theta_rad[idx], reference.k_nm_per_rad[idx], reference.label)
    n = ref.t_s.size - 1
    m = math.ceil(n / r)
    cfg = replace(config, dt_s=solve_dt_s, plant_substeps=1, feedback="true")
    sel = ref.t_s >= t_from_s - 1e-12
    n_sel = int(sel.sum())
    wk = math.sqrt(stiffness_weight)
    ck = (joint.c_k0_nm_per_rad_psi, joint.c_k1_nm_per_rad_psi)

    mp = [_pressure_pulse_matrix(p, solve_dt_s, n, r, m) for p in pumps]

    def rollout(v: np.ndarray) -> tuple[JointRun, np.ndarray, float]:
        run = simulate_joint(VoltageSequenceController(v, coarse_dt_s, solve_dt_s), ref, joint, pumps, config=cfg)
        res = np.concatenate([(run.theta_rad - ref.theta_rad)[sel], wk * (run.k_eq_nm_per_rad - ref.k_nm_per_rad)[sel]])
        return run, res, float(res @ res) / n_sel

    if initial_voltage_v is None:
        tc = np.minimum(np.arange(m) * r, n)
        p0, p1 = stiffness_angle_feedforward(joint, ref.theta_rad[tc], ref.k_nm_per_rad[tc])
        v = np.column_stack([p0 / dc_gain_psi_per_v(pumps[0]), p1 / dc_gain_psi_per_v(pumps[1])])
    else:
        v = np.asarray(initial_voltage_v, dtype=float).reshape(m, 2)
    v = np.clip(v, V_MIN_V, V_MAX_V)
    run, res, cost = rollout(v)
    history = [cost]
    lam = 1e-6
    done = 0
    for _ in range(iterations):
        if cost < FLOOR_COST_RESOLUTION:
            break
        fx, fp, _ = _sensitivity_rows(run, joint, solve_dt_s)
        # pressures' sensitivity to the 2m voltages: columns [ch0 0..m-1, ch1 0..m-1]
        dp = [np.hstack([mp[0], np.zeros_like(mp[0])]), np.hstack([np.zeros_like(mp[1]), mp[1]])]
        # the P >= 0 projection: where a pressure sits at zero it does not respond
        for c in range(2):
            dp[c][run.pressure_psi[:, c] <= 0.0, :] = 0.0
        s = np.zeros((2, 2 * m))
        jac_th = np.empty((n + 1, 2 * m))
        jac_th[0] = 0.0
        for j in range(n):
            s = (fx[j] @ s + np.outer(fp[j, :, 0], 0.5 * (dp[0][j] + dp[0][j + 1]))
                 + np.outer(fp[j, :, 1], 0.5 * (dp[1][j] + dp[1][j + 1])))
            jac_th[j + 1] = s[0]
        jac_k = wk * (ck[0] * dp[0] + ck[1] * dp[1])
        jac = np.vstack([jac_th[sel], jac_k[sel]]) / math.sqrt(n_sel)
        rr = res / math.sqrt(n_sel)
        x0 = np.concatenate([v[:, 0], v[:, 1]])
        improved = False
        for _try in range(3):
            a = np.vstack([jac, math.sqrt(lam) * np.eye(2 * m)])
            b = np.concatenate([jac @ x0 - rr, math.sqrt(lam) * x0])
            sol = scipy.optimize.lsq_linear(a, b, bounds=(V_MIN_V, V_MAX_V), method="bvls", lsmr_tol="auto")
            v_new = np.column_stack([sol.x[:m], sol.x[m:]])
            run_new, res_new, cost_new = rollout(v_new)
            if cost_new < cost:
                v, run, res, cost = v_new, run_new, res_new, cost_new
                lam = max(lam / 3.0, 1e-7)
                improved = True
                break
            lam *= 10.0
        if not improved:
            break
        done += 1
        history.append(cost)
        if history[-2] - cost < 1e-4 * history[-2]:
            break
    final = simulate_joint(VoltageSequenceController(v, coarse_dt_s, config.dt_s), reference, joint, pumps, config=config)
    met = run_metrics(final, t_from_s)
    return FloorResult(v, coarse_dt_s, final, met.rms_angle_error_rad, met.rms_stiffness_error, t_from_s,
                       stiffness_weight, done, tuple(history))
