"""Beyond the thesis: a preview controller that inverts the plant on the known reference, and
the voltage-limited floor — the lowest tracking error any controller can reach on the model
under the [0, 12] V limits, estimated by a constrained optimal-control solve.

Units as in :mod:`kinematics.pouch_model` (SI, pressure in psi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import scipy.optimize
import scipy.signal

from kinematics.control import HierarchicalController, HierarchicalGains, PressurePIDGains, _sat
from kinematics.pouch_model import TABLE2_JOINT, JointParams
from kinematics.pump import TABLE2_PUMP, V_MAX_V, V_MIN_V, PumpChannelParams, dc_gain_psi_per_v
from kinematics.simulate_joint import JointRun, Reference, SimConfig, joint_step_exact, run_metrics, simulate_joint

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
    half = min(int(math.ceil(4.0 * sigma_s / dt_s)), x.size - 1)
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
    span = joint.theta_max_rad - joint.theta_min_rad
    p0 = k * (th - joint.theta_min_rad) / (joint.c_k0_nm_per_rad_psi * span)
    p1 = k * (joint.theta_max_rad - th) / (joint.c_k1_nm_per_rad_psi * span)
    b = joint.c_b0_nms_per_rad_psi * p0 + joint.c_b1_nms_per_rad_psi * p1
    th_eq = th + (joint.inertia_kg_m2 * d2 + b * d1) / k
    th_eq = np.clip(th_eq, joint.theta_min_rad, joint.theta_max_rad)
    p = np.empty((th.size, 2))
    p[:, 0] = np.maximum(k * (th_eq - joint.theta_min_rad) / (joint.c_k0_nm_per_rad_psi * span), 0.0)
    p[:, 1] = np.maximum(k * (joint.theta_max_rad - th_eq) / (joint.c_k1_nm_per_rad_psi * span), 0.0)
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
            zi = np.array([a * w0 + 0.5 * gain * tau[0]])
            w[1:], _ = scipy.signal.lfilter([0.5 * gain, 0.5 * gain], [1.0, -a], tau[1:], zi=zi)
        vc = (pump.L_m_h * np.gradient(tau, dt) + pump.R_m_ohm * tau + pump.K_t_nm_per_a * pump.K_v_v_s_per_rad * w) / pump.K_t_nm_per_a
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

    __slots__ = ("dt_s", "ff", "hl", "low", "pressure_demand_psi", "_p", "_v", "_th", "_k", "_n", "_ffg")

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
        self._ffg = (low_level[0].ff_v_per_psi, low_level[1].ff_v_per_psi)
        self.pressure_demand_psi = (math.nan, math.nan)

    def reset(self) -> None:
        self.hl.reset()
        self.pressure_demand_psi = (math.nan, math.nan)

    def step(self, t_s: float, theta_des_rad: float, k_des_nm_per_rad: float,
             theta_meas_rad: float, p0_meas_psi: float, p1_meas_psi: float) -> tuple[float, float]:
        i = int(t_s / self.dt_s + 0.5)
        i = 0 if i < 0 else (self._n - 1 if i >= self._n else i)
        pff = self._p[i]
        p0, p1 = self.hl.high_level(self._th[i], self._k[i], theta_meas_rad, p0_meas_psi, p1_meas_psi, (pff[0], pff[1]))
        self.pressure_demand_psi = (p0, p1)
        vff = self._v[i]
        v0 = self.low[0].step(p0, p0_meas_psi, vff[0] + self._ffg[0] * (p0 - pff[0]))
        v1 = self.low[1].step(p1, p1_meas_psi, vff[1] + self._ffg[1] * (p1 - pff[1]))
        return v0, v1

    def state(self) -> dict[str, object]:
        return {"high_level": self.hl.state()}


# --- playback of a voltage sequence ---------------------------------------------------------


class VoltageSequenceController:
    """Plays back piecewise-constant voltages ``v[m]`` on ``[m dt_seq, (m+1) dt_seq)``."""

    __slots__ = ("dt_s", "seq_dt_s", "v", "pressure_demand_psi")

    def __init__(self, v_v: np.ndarray, seq_dt_s: float, dt_s: float = 1e-3) -> None:
        self.dt_s = dt_s
        self.seq_dt_s = seq_dt_s
        self.v = [(_sat(float(a)), _sat(float(b))) for a, b in np.asarray(v_v, dtype=float)]
        self.pressure_demand_psi = (math.nan, math.nan)

    def reset(self) -> None:
        pass

    def step(self, t_s: float, theta_des_rad: float, k_des_nm_per_rad: float,
             theta_meas_rad: float, p0_meas_psi: float, p1_meas_psi: float) -> tuple[float, float]:
        m = int((t_s + 1e-9) / self.seq_dt_s)
        return self.v[m if m < len(self.v) else -1]

    def state(self) -> dict[str, object]:
        return {}


# --- the voltage-limited floor --------------------------------------------------------------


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
    from kinematics.pump import discretize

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
    r = int(round(coarse_dt_s / solve_dt_s))
    step_ratio = int(round(solve_dt_s / reference.dt_s))
    if abs(step_ratio * reference.dt_s - solve_dt_s) > 1e-12 or step_ratio < 1:
        raise ValueError("solve_dt_s must be a multiple of the reference step")
    idx = np.arange(0, reference.t_s.size, step_ratio)
    ref = Reference(reference.t_s[idx], reference.theta_rad[idx], reference.k_nm_per_rad[idx], reference.label)
    n = ref.t_s.size - 1
    m = int(math.ceil(n / r))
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
        span = joint.theta_max_rad - joint.theta_min_rad
        tc = np.minimum(np.arange(m) * r, n)
        th, kk = ref.theta_rad[tc], ref.k_nm_per_rad[tc]
        v = np.column_stack([
            kk * (th - joint.theta_min_rad) / (joint.c_k0_nm_per_rad_psi * span) / dc_gain_psi_per_v(pumps[0]),
            kk * (joint.theta_max_rad - th) / (joint.c_k1_nm_per_rad_psi * span) / dc_gain_psi_per_v(pumps[1]),
        ])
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
            s = fx[j] @ s + np.outer(fp[j, :, 0], 0.5 * (dp[0][j] + dp[0][j + 1])) + np.outer(fp[j, :, 1], 0.5 * (dp[1][j] + dp[1][j + 1]))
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
