"""The controller bank: every joint's estimator and controller, one call per control period, from
measured signals to pump voltages. The simulator calls it between its simulated sensors and
pumps; the bench runtime calls the same object with the Arduino's readings.

Interface (stable; n joints, in the chain's joint order)::

    bank = make_controller_bank(joint_names, actuators, inertia_kg_m2, estimators, pumps,
                                stiffness_nm_per_rad, controller="model-based", estimator="kalman",
                                dt_s=1e-3)     # pumps: each joint's (top, bottom) pump-channels
    bank.reset()                       # before a run: forget every estimate and integral
    volts = bank.step(sensor_volts,    # 2 x n: (top, bottom) sensor voltages Vs0, Vs1, V
                      pressures_psi,   # 2 x n: (top, bottom) measured pouch pressures, psi
                      theta_des_rad,   # n: desired joint angles, rad
                      k_des_nm_per_rad,  # n: desired joint stiffnesses, N m/rad
                      tau_ff_nm,       # n: torque the chain's dynamics ask of each joint at the
                                       #    reference (pin.rnea along the desired path), N m
                      omega_des_rad_s, # n: desired joint rates, rad/s (zeros if omitted)
                      tau_load_nm)     # n: the load each estimator expects, N m (tau_ff if
                                       #    omitted; the simulator gives tau_ff with the gravity
                                       #    moved to the last estimated configuration)
    # volts: 2 x n (top, bottom) pump voltages in [0, 12] V, to hold for one period
    bank.theta_hat_rad, bank.omega_hat_rad_s   # n: the estimates this step used
    bank.pressure_demand_psi                   # 2 x n: what the pressure loops were asked for
    bank.gains_report()                        # per joint: gains, bandwidths, margins (JSON-ready)

``step`` must be called once per ``dt_s`` (the period the gains and the filter were designed
for). Everything the bank remembers is in the arrays ``bank.state`` (one row per joint) and is
cleared by ``reset``; parameters are in ``bank.params``. One compiled call runs every joint
(:func:`bank_step`), so a 20-joint bank costs a few microseconds. Estimators: ``kalman``
(:mod:`kinematics.control.kalman`, the default) or ``bayes`` (Algorithm 1,
:func:`kinematics.control.estimation.bayes_filter_step`). Controllers: ``model-based``
(:mod:`kinematics.control.design`: per-joint torque feedback and pressure loops designed from the
joint's own plant, feedforward ``tau_ff`` turned into pressures by
:func:`kinematics.plant.pouch.torque_stiffness_pressures`) or ``hierarchical`` (thesis chapter 5,
:mod:`kinematics.control.hierarchical`, the law the single-joint controller runs); ``none`` only
estimates (open loop: the caller drives the pumps). Pressures in psi, as everywhere in
:mod:`kinematics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np

from kinematics.control import hierarchical as law
from kinematics.control.controllers import HierarchicalGains, high_gain_vector, pid_gain_vector, pressure_pid_gains_for
from kinematics.control.design import AngleLoopGains, PressureLoopGains, design_angle_loop, design_pressure_loop
from kinematics.control.estimation import EstimatorParams, bayes_filter_step
from kinematics.control.kalman import N_ESTIMATOR_STATE, X_OMEGA, X_STARTED, X_THETA, kalman_step
from kinematics.plant.chain_dynamics import ChainActuators
from kinematics.plant.compiled import kernel
from kinematics.plant.pouch import TABLE2_JOINT, feedforward_pressures, torque_stiffness_pressures
from kinematics.plant.pump import PumpChannelParams, sustained_pressure_psi

BankController = Literal["model-based", "hierarchical", "none"]
PumpPair = tuple[PumpChannelParams, PumpChannelParams]
"""a joint's (top, bottom) pump-channels"""
SIDES = ("top", "bottom")
BankEstimator = Literal["kalman", "bayes"]
CONTROLLER_CODES = {"none": 0, "hierarchical": 1, "model-based": 2}
ESTIMATOR_CODES = {"bayes": 0, "kalman": 1}

# The chapter 5 gains as the chain runs them: each joint feeds back its own estimate, whose sensor
# noise the thesis's chapter 5 (fed the true angle) never saw; differentiated at 1 kHz it drives
# the pumps bang-bang. Low-passing the estimate (20 ms) and the error derivative (40 ms) cuts the
# time the pumps spend saturated from ~50 % to under 1 % on the 3-DOF tip circle (issue 7).
CHAIN_HIERARCHICAL_GAINS = HierarchicalGains(angle_filter_s=0.02, derivative_filter_s=0.04)
# Stiffness gains of HierarchicalGains were tuned on Table 2's joint (c = 0.5 N m/(rad psi)); a
# joint with smaller c gets them scaled by TABLE2_C / c, so a stiffness error asks for the same
# pressure change relative to what its pouches can give.
TABLE2_C_NM_PER_RAD_PSI = TABLE2_JOINT.c_k0_nm_per_rad_psi
# The Kalman filter's torque disturbance per period, as a fraction of the most torque the joint's
# top pouch gives at 0 rad: **assumption**, what the decentralised model leaves out (coupling,
# the chain being off its reference) is a small share of what the pouches carry, plus the gravity
# coupling to the other joints times their estimates' noise; where it is not, the filter's
# innovation gate takes over. 0.5 % tracked best of 0.2-8 % on the shipped 3-DOF and generated 4-
# and 5-joint chains (0.2 % trusts the model more than hardware would deserve).
KALMAN_TORQUE_STD_FRACTION = 0.005

# With Algorithm 1 (no rate estimate), the rate the model-based controller damps with is the
# estimate's difference low-passed with this time constant, s.
BAYES_RATE_FILTER_S = 0.02

# Columns of ``params`` (one row per joint).
(C0, C1, CB0, CB1, TH_MIN, TH_MAX, PASSIVE_K, PASSIVE_B, INERTIA, P_MAX,
 E_CT1, E_CT2, E_SV0, E_CB1, E_CB2, E_SV1, E_SW, E_TORQUE_STD, M_KP, M_KI, M_KD) = range(21)
HIGH = 21  # the hierarchical gains, law.N_HIGH_GAINS columns
LOW0 = HIGH + law.N_HIGH_GAINS  # the top pressure loop's gains, law.N_PID_GAINS columns
LOW1 = LOW0 + law.N_PID_GAINS
N_PARAMS = LOW1 + law.N_PID_GAINS
# Columns of ``state``: the estimator's, the hierarchical law's, the model-based law's (integral
# of the angle error, whether its torque was clipped), each pressure loop's.
EST = 0
S_HIGH = N_ESTIMATOR_STATE
S_M_INT = S_HIGH + law.N_HIGH_STATE
S_M_CLIPPED = S_M_INT + 1
S_LOW0 = S_M_CLIPPED + 1
S_LOW1 = S_LOW0 + law.N_PID_STATE
N_STATE = S_LOW1 + law.N_PID_STATE
# Rows of ``measured``, ``reference`` and ``output`` (2-D, one column per joint).
(SENSOR_TOP, SENSOR_BOTTOM, PRESSURE_TOP, PRESSURE_BOTTOM) = range(4)
(R_THETA, R_OMEGA, R_K, R_TAU, R_LOAD, R_Q_FEEDBACK, R_V_FEEDBACK) = range(7)
(O_V_TOP, O_V_BOTTOM, O_DEMAND_TOP, O_DEMAND_BOTTOM) = range(4)
# Scalars: control period s, estimator code, controller code, the Bayes rate filter's coefficient.
(SC_DT, SC_ESTIMATOR, SC_CONTROLLER, SC_RATE_ALPHA) = range(4)


@dataclass(frozen=True)
class JointGainDesign:
    """What :func:`kinematics.control.design` made of one joint."""

    name: str
    pressure: tuple[PressureLoopGains, PressureLoopGains]
    """the (top, bottom) pump-channels' loops"""
    angle: AngleLoopGains


class ControllerBank:
    """Every joint's estimator and controller (see the module docstring for the interface)."""

    def __init__(self, joint_names: Sequence[str], params: np.ndarray, scalars: np.ndarray,
                 designs: tuple[JointGainDesign, ...], controller: str, estimator: str) -> None:
        self.joint_names = tuple(joint_names)
        self.params = params
        self.scalars = scalars
        self.designs = designs
        self.controller = controller
        self.estimator = estimator
        n = len(self.joint_names)
        self.state = np.zeros((n, N_STATE))
        self.measured = np.zeros((4, n))
        self.reference = np.zeros((7, n))
        self.output = np.zeros((4, n))
        self.reset()

    @property
    def n(self) -> int:
        return len(self.joint_names)

    @property
    def dt_s(self) -> float:
        return float(self.scalars[SC_DT])

    def reset(self) -> None:
        """Forget every estimate, integral and previous sample."""
        self.state[:] = 0.0
        for row in self.state:
            row[S_HIGH:S_HIGH + law.N_HIGH_STATE] = law.new_high_state()
            row[S_LOW0:S_LOW0 + law.N_PID_STATE] = law.new_pid_state()
            row[S_LOW1:S_LOW1 + law.N_PID_STATE] = law.new_pid_state()
        self.reference[R_Q_FEEDBACK:] = math.nan
        self.output[:] = 0.0

    def step(self, sensor_volts: np.ndarray, pressures_psi: np.ndarray, theta_des_rad: np.ndarray,
             k_des_nm_per_rad: np.ndarray, tau_ff_nm: np.ndarray, omega_des_rad_s: np.ndarray | None = None,
             tau_load_nm: np.ndarray | None = None) -> np.ndarray:
        """One control period from measured signals: the pump voltages (2 x n, V)."""
        self.measured[SENSOR_TOP:SENSOR_BOTTOM + 1] = sensor_volts
        self.measured[PRESSURE_TOP:PRESSURE_BOTTOM + 1] = pressures_psi
        self.reference[R_THETA] = theta_des_rad
        self.reference[R_OMEGA] = 0.0 if omega_des_rad_s is None else omega_des_rad_s
        self.reference[R_K] = k_des_nm_per_rad
        self.reference[R_TAU] = tau_ff_nm
        self.reference[R_LOAD] = tau_ff_nm if tau_load_nm is None else tau_load_nm
        self.compute()
        return self.output[O_V_TOP:O_V_BOTTOM + 1].copy()

    def compute(self) -> None:
        """:meth:`step` on the signals already in ``measured`` and ``reference`` (the simulator
        writes them in place); the answer is in ``output``."""
        bank_step(self.params, self.state, self.scalars, self.measured, self.reference, self.output)

    @property
    def theta_hat_rad(self) -> np.ndarray:
        return self.state[:, EST + X_THETA]

    @property
    def omega_hat_rad_s(self) -> np.ndarray:
        return self.state[:, EST + X_OMEGA]

    @property
    def pressure_demand_psi(self) -> np.ndarray:
        return self.output[O_DEMAND_TOP:O_DEMAND_BOTTOM + 1]

    def gains_report(self) -> dict[str, Any]:
        """Per joint, the gains and what the design says of them (JSON-ready)."""
        out: dict[str, Any] = {"controller": self.controller, "estimator": self.estimator, "joints": {}}
        p = self.params
        for i, name in enumerate(self.joint_names):
            joint: dict[str, Any] = {"kalman_torque_std_nm": float(p[i, E_TORQUE_STD]),
                                     "p_max_psi": float(p[i, P_MAX]), "inertia_kg_m2": float(p[i, INERTIA])}
            if self.controller == "model-based":
                design = self.designs[i]
                joint["pressure_loop"] = {side: asdict(loop) for side, loop in zip(SIDES, design.pressure, strict=True)}
                joint["angle_loop"] = design.angle.as_dict()
            elif self.controller == "hierarchical":
                g = p[i, HIGH:HIGH + law.N_HIGH_GAINS]
                joint["high_level"] = {"kp_theta_psi_per_rad": float(g[law.G_KP_TH]),
                                       "ki_theta_psi_per_rad_s": float(g[law.G_KI_TH]),
                                       "kd_theta_psi_s_per_rad": float(g[law.G_KD_TH]),
                                       "kp_k_psi_rad_per_nm": float(g[law.G_KP_K]),
                                       "ki_k_psi_rad_per_nm_s": float(g[law.G_KI_K])}
            if self.controller != "none":
                joint["low_level"] = {side: {"ff_v_per_psi": float(low[law.L_FF]), "kp_v_per_psi": float(low[law.L_KP]),
                                             "ki_v_per_psi_s": float(low[law.L_KI])}
                                      for side, low in zip(SIDES, (p[i, LOW0:LOW0 + law.N_PID_GAINS],
                                                                   p[i, LOW1:LOW1 + law.N_PID_GAINS]), strict=True)}
            out["joints"][name] = joint
        return out


def make_controller_bank(
    joint_names: Sequence[str],
    actuators: ChainActuators,
    inertia_kg_m2: np.ndarray,
    estimators: Sequence[EstimatorParams],
    pumps: Sequence[PumpPair],
    stiffness_nm_per_rad: np.ndarray,
    controller: BankController = "model-based",
    estimator: BankEstimator = "kalman",
    dt_s: float = 1e-3,
    hierarchical_gains: HierarchicalGains = CHAIN_HIERARCHICAL_GAINS,
) -> ControllerBank:
    """A bank for these joints: ``actuators`` their pouch maps and limits, ``inertia_kg_m2`` each
    joint's link inertia about its axis at the working configuration (the diagonal of ``pin.crba``),
    ``estimators`` each joint's sensor lines and variances, ``pumps`` each joint's (top, bottom)
    pump-channels, ``stiffness_nm_per_rad`` the stiffness each joint will be asked for (the
    operating point the gains are designed at). Each pressure loop is designed for its own
    pump-channel; each joint plans with the pressure both its pumps sustain."""
    if controller not in CONTROLLER_CODES or estimator not in ESTIMATOR_CODES:
        raise ValueError(f"unknown controller {controller!r} or estimator {estimator!r}")
    n = len(joint_names)
    a = actuators
    p = np.zeros((n, N_PARAMS))
    p_max = np.array([sustained_pressure_psi(pair) for pair in pumps])
    p[:, C0], p[:, C1] = a.c_k0_nm_per_rad_psi, a.c_k1_nm_per_rad_psi
    p[:, CB0], p[:, CB1] = a.c_b0_nms_per_rad_psi, a.c_b1_nms_per_rad_psi
    p[:, TH_MIN], p[:, TH_MAX] = a.theta_min_rad, a.theta_max_rad
    p[:, PASSIVE_K], p[:, PASSIVE_B] = a.passive_k_nm_per_rad, a.passive_b_nms_per_rad
    p[:, INERTIA], p[:, P_MAX] = inertia_kg_m2, p_max
    for i, e in enumerate(estimators):
        p[i, E_CT1:E_SW + 1] = e.ct1_v_per_rad, e.ct2_v, e.s_v0_v2, e.cb1_v_per_rad, e.cb2_v, e.s_v1_v2, e.s_w_rad2
    torque = a.c_k0_nm_per_rad_psi * p_max * a.theta_max_rad  # the top pouch's most at 0 rad
    p[:, E_TORQUE_STD] = KALMAN_TORQUE_STD_FRACTION * torque

    designs: list[JointGainDesign] = []
    if controller == "model-based":
        loops: dict[PumpChannelParams, PressureLoopGains] = {}  # designed once per distinct pump-channel
        for i, name in enumerate(joint_names):
            for channel in pumps[i]:
                if channel not in loops:
                    loops[channel] = design_pressure_loop(channel, dt_s)
            pressure = (loops[pumps[i][0]], loops[pumps[i][1]])
            designs.append(_design_joint(p[i], name, a, i, float(stiffness_nm_per_rad[i]), pumps[i], pressure, dt_s))
    else:
        k_scale = TABLE2_C_NM_PER_RAD_PSI / (0.5 * (a.c_k0_nm_per_rad_psi + a.c_k1_nm_per_rad_psi))
        for i in range(n):
            p[i, HIGH:HIGH + law.N_HIGH_GAINS] = high_gain_vector(hierarchical_gains, dt_s, float(k_scale[i]))
            for column, channel in zip((LOW0, LOW1), pumps[i], strict=True):
                p[i, column:column + law.N_PID_GAINS] = pid_gain_vector(pressure_pid_gains_for(channel), dt_s)
    scalars = np.array([dt_s, ESTIMATOR_CODES[estimator], CONTROLLER_CODES[controller],
                        law.filter_coefficient(BAYES_RATE_FILTER_S, dt_s)], dtype=float)
    return ControllerBank(joint_names, p, scalars, tuple(designs), controller, estimator)


def _crossover_hz(loop: PressureLoopGains) -> float:
    return loop.report.crossover_hz if loop.report.crossover_hz is not None else math.inf


def _design_joint(row: np.ndarray, name: str, a: ChainActuators, i: int, stiffness_nm_per_rad: float, pumps: PumpPair,
                  pressure: tuple[PressureLoopGains, PressureLoopGains], dt_s: float) -> JointGainDesign:
    """Joint ``i``'s model-based gains into its ``row`` of the bank's parameters: each pump-channel's
    PI (``pressure``), the angle loop placed with the slower of the two pressure loops inside it."""
    # damping at the operating point: (22)-(23) at mid-range for the commanded stiffness
    p0, p1 = feedforward_pressures.py_func(0.5 * (a.theta_min_rad[i] + a.theta_max_rad[i]), stiffness_nm_per_rad,
                                           a.c_k0_nm_per_rad_psi[i], a.c_k1_nm_per_rad_psi[i], a.theta_min_rad[i],
                                           a.theta_max_rad[i])
    b = a.c_b0_nms_per_rad_psi[i] * p0 + a.c_b1_nms_per_rad_psi[i] * p1 + a.passive_b_nms_per_rad[i]
    k = stiffness_nm_per_rad + a.passive_k_nm_per_rad[i]
    # what the pouches add to either side at mid-range
    authority = (0.25 * (a.c_k0_nm_per_rad_psi[i] + a.c_k1_nm_per_rad_psi[i]) * row[P_MAX]
                 * (a.theta_max_rad[i] - a.theta_min_rad[i]))
    slow = 1 if _crossover_hz(pressure[1]) < _crossover_hz(pressure[0]) else 0
    angle = design_angle_loop(float(row[INERTIA]), float(k), float(b), pumps[slow], pressure[slow], dt_s, float(authority))
    row[M_KP], row[M_KI], row[M_KD] = angle.kp_nm_per_rad, angle.ki_nm_per_rad_s, angle.kd_nms_per_rad
    # a link whose inertia matters at the angle loop's bandwidth (J omega_b^2 beside its spring)
    # moves in ways its decentralised model cannot foresee: trust the model less
    omega_b = 2.0 * math.pi * angle.target_bandwidth_hz
    row[E_TORQUE_STD] *= 1.0 + row[INERTIA] * omega_b * omega_b / k
    for column, channel, loop in zip((LOW0, LOW1), pumps, pressure, strict=True):
        low = pressure_pid_gains_for(channel, kp_v_per_psi=loop.kp_v_per_psi, ki_v_per_psi_s=loop.ki_v_per_psi_s)
        row[column:column + law.N_PID_GAINS] = pid_gain_vector(low, dt_s)
    return JointGainDesign(name, pressure, angle)


@kernel
def _estimate(prm: np.ndarray, st: np.ndarray, dt: float, rate_alpha: float, kalman: bool, vs0: float, vs1: float,
              p0: float, p1: float, load: float) -> None:  # pragma: no cover - compiled
    """One joint's estimator over one period, in place on its state row."""
    k0 = prm[C0] * p0
    k1 = prm[C1] * p1
    if kalman:
        b = prm[CB0] * p0 + prm[CB1] * p1 + prm[PASSIVE_B]
        kalman_step(st[EST:EST + N_ESTIMATOR_STATE], vs0, vs1, k0, k1, b, prm[TH_MIN], prm[TH_MAX], prm[PASSIVE_K],
                    prm[INERTIA], load, dt, prm[E_CT1], prm[E_CT2], prm[E_SV0], prm[E_CB1], prm[E_CB2], prm[E_SV1],
                    prm[E_TORQUE_STD])
        return
    started = st[EST + X_STARTED] > 0.5
    previous = st[EST + X_THETA]
    theta = bayes_filter_step(previous, started, vs0, vs1, k0, k1, prm[TH_MIN], prm[TH_MAX], prm[PASSIVE_K], load,
                              prm[E_CT1], prm[E_CT2], prm[E_SV0], prm[E_CB1], prm[E_CB2], prm[E_SV1], prm[E_SW])
    if started:
        st[EST + X_OMEGA] += rate_alpha * ((theta - previous) / dt - st[EST + X_OMEGA])
    st[EST + X_THETA] = theta
    st[EST + X_STARTED] = 1.0


@kernel
def _model_based(prm: np.ndarray, st: np.ndarray, dt: float, theta_des: float, omega_des: float, k_des: float,
                 tau_ff: float, theta: float, omega: float, p0: float,
                 p1: float) -> tuple[float, float, float, float]:  # pragma: no cover
    """The model-based law of one joint: (pump voltages V, pressure demand psi)."""
    e = theta_des - theta
    low0 = st[S_LOW0:S_LOW0 + law.N_PID_STATE]
    low1 = st[S_LOW1:S_LOW1 + law.N_PID_STATE]
    if not (low0[law.Q_SAT] > 0.5 or low1[law.Q_SAT] > 0.5 or st[S_M_CLIPPED] > 0.5):
        st[S_M_INT] += e * dt  # anti-windup: hold while a pump saturates or the torque is clipped
    feedback = prm[M_KP] * e + prm[M_KI] * st[S_M_INT] + prm[M_KD] * (omega_des - omega)
    damping = prm[CB0] * p0 + prm[CB1] * p1 + prm[PASSIVE_B]
    # the springs hold the chain's torque, the hinge's own spring and the damping along the path
    wanted = tau_ff + prm[PASSIVE_K] * theta_des + damping * omega_des + feedback
    d0, d1, _, used = torque_stiffness_pressures(theta_des, k_des, wanted, prm[C0], prm[C1], prm[TH_MIN], prm[TH_MAX],
                                                 prm[P_MAX])
    st[S_M_CLIPPED] = 1.0 if used != wanted else 0.0
    v0 = law.pressure_pid_step(prm[LOW0:LOW0 + law.N_PID_GAINS], low0, dt, d0, p0, 0.0, 0.0)
    v1 = law.pressure_pid_step(prm[LOW1:LOW1 + law.N_PID_GAINS], low1, dt, d1, p1, 0.0, 0.0)
    return v0, v1, d0, d1


@kernel
def bank_step(params: np.ndarray, state: np.ndarray, scalars: np.ndarray, measured: np.ndarray, reference: np.ndarray,
              output: np.ndarray) -> None:  # pragma: no cover - compiled
    """Every joint's estimator and controller over one period (see :class:`ControllerBank`)."""
    dt = scalars[SC_DT]
    kalman = scalars[SC_ESTIMATOR] > 0.5
    controller = int(scalars[SC_CONTROLLER])
    for i in range(params.shape[0]):
        prm = params[i]
        st = state[i]
        p0 = measured[PRESSURE_TOP, i]
        p1 = measured[PRESSURE_BOTTOM, i]
        _estimate(prm, st, dt, scalars[SC_RATE_ALPHA], kalman, measured[SENSOR_TOP, i], measured[SENSOR_BOTTOM, i], p0, p1,
                  reference[R_LOAD, i])
        if controller == 0:
            continue
        theta = st[EST + X_THETA]
        omega = st[EST + X_OMEGA]
        if reference[R_Q_FEEDBACK, i] == reference[R_Q_FEEDBACK, i]:  # a feedback override (simulation only)
            theta = reference[R_Q_FEEDBACK, i]
            omega = reference[R_V_FEEDBACK, i]
        theta_des = reference[R_THETA, i]
        k_des = reference[R_K, i]
        if controller == 1:
            f0: float
            f1: float
            f0, f1 = feedforward_pressures(theta_des, k_des, prm[C0], prm[C1], prm[TH_MIN], prm[TH_MAX])
            v0, v1, d0, d1 = law.hierarchical_step(
                prm[HIGH:HIGH + law.N_HIGH_GAINS], prm[LOW0:LOW0 + law.N_PID_GAINS], prm[LOW1:LOW1 + law.N_PID_GAINS],
                st[S_HIGH:S_HIGH + law.N_HIGH_STATE], st[S_LOW0:S_LOW0 + law.N_PID_STATE],
                st[S_LOW1:S_LOW1 + law.N_PID_STATE], dt, theta_des, k_des, theta, p0, p1, prm[C0], prm[C1], f0, f1,
                0.0, 0.0, 0.0, 0.0)
        else:
            v0, v1, d0, d1 = _model_based(prm, st, dt, theta_des, reference[R_OMEGA, i], k_des, reference[R_TAU, i], theta,
                                          omega, p0, p1)
        output[O_V_TOP, i] = v0
        output[O_V_BOTTOM, i] = v1
        output[O_DEMAND_TOP, i] = d0
        output[O_DEMAND_BOTTOM, i] = d1
