"""Fixed-step, seeded simulation of one pouch-motor joint with its two pump-channels, dual
sensors, estimators and a per-joint controller.

Timing. The controller runs every ``dt_s`` (default 1 ms, 1 kHz). At ``t_k = k dt`` it reads
the state (sensors, pressures), computes voltages, and they are held (zero-order hold) over
``[t_k, t_k+1)``. Over that interval the plant is advanced ``plant_substeps`` times:

- each pump-channel by its exact ZOH discretisation (:func:`kinematics.plant.pump.discretize`), then
  the pouch pressure is projected onto ``P >= 0``;
- the joint (4) exactly at frozen pressure: over a sub-step the pressures are frozen at the
  average of their start and end values, which makes (4) a linear constant-coefficient
  oscillator solved in closed form (:func:`kinematics.plant.pouch.exact_joint_step`). Unconditionally stable, and
  second-order accurate in the pressure variation.

End stops. The equilibrium (1) is always inside the limits (the springs' rest angles are the
limits), but the barely damped link swings past it, so the links collide at the limits: the stiff
spring-damper stop of :func:`kinematics.plant.pouch.end_stop` (the chain simulator's stop, scaled
to the pouch stiffness). A sub-step that starts beyond a limit adds the stop's stiffness, damping
and rest angle to (4) over the whole sub-step, which keeps the step exact and linear. Units as in
:mod:`kinematics.plant.pouch` (SI, pressure in psi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal, TypedDict

import numpy as np

from kinematics.control.controllers import JointController
from kinematics.control.estimation import EstimatorParams, estimate_angle, estimator_params_for
from kinematics.control.reference import Reference
from kinematics.plant.compiled import kernel
from kinematics.plant.pouch import (
    MIN_STIFFNESS_NM_PER_RAD,
    TABLE2_JOINT,
    JointParams,
    equilibrium_angle,
    exact_joint_step,
    spring_rest_angle,
    stiffness_angle_feedforward,
)
from kinematics.plant.pump import (
    TABLE2_PUMP,
    V_MAX_V,
    V_MIN_V,
    PumpChannelParams,
    discretize,
    saturate_voltage,
    steady_state,
    steady_state_voltage,
    zoh_step,
)
from kinematics.plant.sensors import DEFAULT_SENSORS, DualSensorParams, draw_noise, play, sensor_voltages

DEFAULT_CONTROL_RATE_HZ = 1000.0  # thesis gives none; 1 kHz is an ordinary embedded loop rate

Feedback = Literal["true", "deterministic", "filter", "none"]
"""the angle fed back: ground truth, estimate (15), Algorithm 1, or none (the reference itself: a
joint without sensors, whose controller acts by feedforward through the pressure loops alone)"""


# --- the simulation -------------------------------------------------------------------------


@dataclass(frozen=True)
class SimConfig:
    """How to run one joint simulation."""

    dt_s: float = 1.0 / DEFAULT_CONTROL_RATE_HZ  # control period (1 kHz default)
    plant_substeps: int = 1  # plant steps per control period
    seed: int = 0  # numpy Generator seed for sensor and pressure-sensor noise
    feedback: Feedback = "true"  # angle fed back: ground truth, estimate (15), or Algorithm 1
    initial_theta_rad: float = 0.0  # joint starts at rest here
    initial_pressures_psi: tuple[float, float] = (0.0, 0.0)  # pumps start in steady state here
    # pressure transducer noise (psi, 1 sigma). 0 by default: thesis ch. 5 takes pressures as
    # known; the Honeywell ABP 15 psi sensors of thesis 2.2 are good to ~0.04 psi total error.
    pressure_noise_std_psi: float = 0.0
    external_torque_nm: float = 0.0  # constant load torque on the link, N m


@dataclass(frozen=True)
class JointRun:
    """Time series of one run, sampled at the control instants ``t_s`` (length N+1)."""

    t_s: np.ndarray
    theta_rad: np.ndarray  # true joint angle
    omega_rad_s: np.ndarray  # true joint rate
    tau_m_nm: np.ndarray  # (N+1, 2) pump motor torques
    w_rad_s: np.ndarray  # (N+1, 2) pump speeds
    pressure_psi: np.ndarray  # (N+1, 2) true pouch pressures
    pressure_meas_psi: np.ndarray  # (N+1, 2) measured pouch pressures
    sensor_v: np.ndarray  # (N+1, 2) sensor voltages Vs0, Vs1
    theta_det_rad: np.ndarray  # deterministic estimate (15)
    theta_filter_rad: np.ndarray  # Bayes filter, Algorithm 1
    theta_eq_rad: np.ndarray  # equilibrium (1) of the true pressures (NaN when both empty)
    k_eq_nm_per_rad: np.ndarray  # equivalent stiffness (6) of the true pressures
    voltage_v: np.ndarray  # (N+1, 2) applied (saturated) pump voltages
    pressure_demand_psi: np.ndarray  # (N+1, 2) controller's pressure demand (NaN if none)
    theta_des_rad: np.ndarray
    k_des_nm_per_rad: np.ndarray
    feedback: str = "true"
    seed: int = 0

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])


class InitialState(TypedDict):
    """The :class:`SimConfig` fields of a starting state."""

    initial_pressures_psi: tuple[float, float]
    initial_theta_rad: float


def initial_state_for_reference(joint: JointParams, theta_des_rad: float, k_des_nm_per_rad: float) -> InitialState:
    """SimConfig fields that start the joint in the steady state of a set-point ((22)-(23))."""
    p0, p1 = stiffness_angle_feedforward(joint, theta_des_rad, k_des_nm_per_rad)
    return {"initial_pressures_psi": (p0, p1), "initial_theta_rad": equilibrium_angle(joint, p0, p1)}


# The plant state, the parameter vector and the recorded row of the compiled loop, by index.
(THETA, OMEGA, TAU0, W0, P0, TAU1, W1, P1, PLAY_TOP, PLAY_BOT) = range(10)
(C0, C1, CB0, CB1, TH_MIN, TH_MAX, INERTIA, TORQUE, SUB_H, SUBSTEPS, FEEDBACK,
 OFF0, EXT0, COMP0, PLAY0, OFF1, EXT1, COMP1, PLAY1, CT1, CT2, S_V0, CB1_V, CB2_V, S_V1, S_W) = range(26)
(R_THETA, R_OMEGA, R_TAU0, R_TAU1, R_W0, R_W1, R_P0, R_P1, R_PM0, R_PM1, R_VS0, R_VS1, R_DET, R_FILTER,
 R_EQ, R_KEQ, R_V0, R_V1, R_PD0, R_PD1, R_THETA_DES, R_K_DES) = range(22)
FEEDBACK_CODES = {"true": 0, "deterministic": 1, "filter": 2, "none": 3}


def _parameters(joint: JointParams, sensors: DualSensorParams, est: EstimatorParams, config: SimConfig) -> np.ndarray:
    top, bot = sensors.top, sensors.bottom
    return np.array([
        joint.c_k0_nm_per_rad_psi, joint.c_k1_nm_per_rad_psi, joint.c_b0_nms_per_rad_psi, joint.c_b1_nms_per_rad_psi,
        joint.theta_min_rad, joint.theta_max_rad, joint.inertia_kg_m2, config.external_torque_nm,
        config.dt_s / config.plant_substeps, config.plant_substeps, FEEDBACK_CODES[config.feedback],
        top.offset_v, top.slope_extension_v_per_rad, top.slope_compression_v_per_rad, top.hysteresis_rad,
        bot.offset_v, bot.slope_extension_v_per_rad, bot.slope_compression_v_per_rad, bot.hysteresis_rad,
        est.ct1_v_per_rad, est.ct2_v, est.s_v0_v2, est.cb1_v_per_rad, est.cb2_v, est.s_v1_v2, est.s_w_rad2,
    ], dtype=float)


@kernel
def _advance(x: np.ndarray, prm: np.ndarray, ad: np.ndarray, bd: np.ndarray, v0: float,
             v1: float) -> None:  # pragma: no cover - compiled
    """The plant over one control period at held voltages: each sub-step, both pump-channels by
    their exact ZOH (:func:`zoh_step`), then the joint exactly at the sub-step's average pressures
    (:func:`exact_joint_step`)."""
    theta, omega = x[THETA], x[OMEGA]
    tq0, wm0, pp0, tq1, wm1, pp1 = x[TAU0], x[W0], x[P0], x[TAU1], x[W1], x[P1]
    for _ in range(int(prm[SUBSTEPS])):
        q0, q1 = pp0, pp1
        tq0, wm0, pp0 = zoh_step(ad[0], bd[0], tq0, wm0, pp0, v0)
        tq1, wm1, pp1 = zoh_step(ad[1], bd[1], tq1, wm1, pp1, v1)
        pa0 = 0.5 * (q0 + pp0)
        pa1 = 0.5 * (q1 + pp1)
        theta, omega = exact_joint_step(theta, omega, prm[C0] * pa0, prm[C1] * pa1, prm[CB0] * pa0 + prm[CB1] * pa1,
                                        prm[TH_MIN], prm[TH_MAX], prm[INERTIA], prm[SUB_H], prm[TORQUE])
    x[THETA], x[OMEGA] = theta, omega
    x[TAU0], x[W0], x[P0], x[TAU1], x[W1], x[P1] = tq0, wm0, pp0, tq1, wm1, pp1


@kernel
def _sense(k: int, x: np.ndarray, prm: np.ndarray, noise: np.ndarray,
           rec: np.ndarray) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Sensors, pressure transducers and both estimates at step ``k``, recorded in ``rec[k]``;
    returns (the angle fed back rad, measured pressures psi)."""
    theta = x[THETA]
    h0 = play(x[PLAY_TOP], theta, prm[PLAY0])
    h1 = play(x[PLAY_BOT], theta, prm[PLAY1])
    x[PLAY_TOP], x[PLAY_BOT] = h0, h1
    vs0, vs1 = sensor_voltages(h0, h1, prm[OFF0], prm[EXT0], prm[COMP0], prm[OFF1], prm[EXT1], prm[COMP1],
                               noise[k, 0], noise[k, 1])
    pm0 = x[P0] + noise[k, 2]
    pm1 = x[P1] + noise[k, 3]
    if pm0 < 0.0:  # a transducer reads no vacuum
        pm0 = 0.0
    if pm1 < 0.0:
        pm1 = 0.0
    det, fil = estimate_angle(vs0, vs1, prm[C0] * pm0, prm[C1] * pm1, prm[TH_MIN], prm[TH_MAX], 0.0, 0.0,
                              prm[CT1], prm[CT2], prm[S_V0], prm[CB1_V], prm[CB2_V], prm[S_V1], prm[S_W])
    k0, k1 = prm[C0] * x[P0], prm[C1] * x[P1]
    keq = k0 + k1
    row = rec[k]
    row[R_THETA], row[R_OMEGA], row[R_TAU0], row[R_TAU1], row[R_W0], row[R_W1] = theta, x[OMEGA], x[TAU0], x[TAU1], x[W0], x[W1]
    row[R_P0], row[R_P1], row[R_PM0], row[R_PM1], row[R_VS0], row[R_VS1] = x[P0], x[P1], pm0, pm1, vs0, vs1
    row[R_DET], row[R_FILTER], row[R_KEQ] = det, fil, keq
    row[R_EQ] = spring_rest_angle(k0, k1, prm[TH_MIN], prm[TH_MAX], 0.0) if keq > MIN_STIFFNESS_NM_PER_RAD else np.nan
    code = prm[FEEDBACK]
    if code == 3:  # no sensors: feed back the reference, so no feedback acts
        return row[R_THETA_DES], pm0, pm1
    return (theta if code == 0 else (det if code == 1 else fil)), pm0, pm1


@kernel
def _control_period(k: int, x: np.ndarray, prm: np.ndarray, ad: np.ndarray, bd: np.ndarray, noise: np.ndarray,
                    rec: np.ndarray, v0: float, v1: float, pd0: float,
                    pd1: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Record the voltages and demands of step ``k - 1`` (the controller's answer), advance the
    plant over that period, then sense at step ``k`` (:func:`_sense`)."""
    if k > 0:
        v0, v1 = saturate_voltage(v0), saturate_voltage(v1)
        rec[k - 1, R_V0], rec[k - 1, R_V1], rec[k - 1, R_PD0], rec[k - 1, R_PD1] = v0, v1, pd0, pd1
        _advance(x, prm, ad, bd, v0, v1)
    return _sense(k, x, prm, noise, rec)


def simulate_joint(
    controller: JointController,
    reference: Reference,
    joint: JointParams = TABLE2_JOINT,
    pumps: tuple[PumpChannelParams, PumpChannelParams] = (TABLE2_PUMP, TABLE2_PUMP),
    sensors: DualSensorParams = DEFAULT_SENSORS,
    estimator: EstimatorParams | None = None,
    config: SimConfig = SimConfig(),
) -> JointRun:
    """Run ``controller`` on the joint over ``reference``'s time grid; return every signal.

    ``estimator`` defaults to one matched to ``sensors`` (:func:`estimator_params_for`).
    Deterministic for a given ``config.seed``. The plant, sensors and estimators of each control
    period are one compiled call; the controller is called in between.
    """
    dt = config.dt_s
    if abs(reference.dt_s - dt) > 1e-12 * max(1.0, dt):
        raise ValueError(f"reference step {reference.dt_s} s differs from the control period {dt} s")
    if abs(getattr(controller, "dt_s", dt) - dt) > 1e-12:
        raise ValueError("controller period differs from the simulation's control period")
    if config.plant_substeps < 1:
        raise ValueError("plant_substeps must be >= 1")
    if config.feedback not in FEEDBACK_CODES:
        raise ValueError(f"unknown feedback {config.feedback!r}")
    est = estimator if estimator is not None else estimator_params_for(sensors)
    n = reference.t_s.size
    h = dt / config.plant_substeps
    channels = (discretize(pumps[0], h), discretize(pumps[1], h))
    ad = np.array([c.ad for c in channels])
    bd = np.array([c.bd for c in channels])
    prm = _parameters(joint, sensors, est, config)

    rng = np.random.default_rng(config.seed)
    noise = np.empty((n, 4))  # sensor noise V (top, bottom), then pressure transducer noise psi
    noise[:, :2] = draw_noise(sensors, rng, n)
    noise[:, 2:] = rng.standard_normal((n, 2)) * config.pressure_noise_std_psi

    x = np.zeros(10)  # at rest, the pumps in the steady state of the initial pressures
    for i, p_init in zip((TAU0, TAU1), config.initial_pressures_psi, strict=True):
        pump = pumps[0] if i == TAU0 else pumps[1]
        x[i:i + 3] = steady_state(pump, steady_state_voltage(pump, p_init))
    x[THETA] = x[PLAY_TOP] = x[PLAY_BOT] = float(config.initial_theta_rad)

    rec = np.empty((n, 22))
    rec[:, R_THETA_DES] = reference.theta_rad
    rec[:, R_K_DES] = reference.k_nm_per_rad
    t_ref, th_ref, k_ref = reference.t_s.tolist(), reference.theta_rad.tolist(), reference.k_nm_per_rad.tolist()
    ctrl_step = controller.step
    period = _control_period
    v0 = v1 = pd0 = pd1 = 0.0
    for k in range(n):
        th_fb, pm0, pm1 = period(k, x, prm, ad, bd, noise, rec, v0, v1, pd0, pd1)
        v0, v1 = ctrl_step(t_ref[k], th_ref[k], k_ref[k], th_fb, pm0, pm1)
        pd0, pd1 = controller.pressure_demand_psi
    rec[n - 1, R_V0:R_PD1 + 1] = (saturate_voltage.py_func(v0), saturate_voltage.py_func(v1), pd0, pd1)
    return JointRun(
        t_s=reference.t_s.copy(),
        theta_rad=rec[:, R_THETA].copy(),
        omega_rad_s=rec[:, R_OMEGA].copy(),
        tau_m_nm=rec[:, R_TAU0:R_TAU1 + 1].copy(),
        w_rad_s=rec[:, R_W0:R_W1 + 1].copy(),
        pressure_psi=rec[:, R_P0:R_P1 + 1].copy(),
        pressure_meas_psi=rec[:, R_PM0:R_PM1 + 1].copy(),
        sensor_v=rec[:, R_VS0:R_VS1 + 1].copy(),
        theta_det_rad=rec[:, R_DET].copy(),
        theta_filter_rad=rec[:, R_FILTER].copy(),
        theta_eq_rad=rec[:, R_EQ].copy(),
        k_eq_nm_per_rad=rec[:, R_KEQ].copy(),
        voltage_v=rec[:, R_V0:R_V1 + 1].copy(),
        pressure_demand_psi=rec[:, R_PD0:R_PD1 + 1].copy(),
        theta_des_rad=rec[:, R_THETA_DES].copy(),
        k_des_nm_per_rad=rec[:, R_K_DES].copy(),
        feedback=config.feedback,
        seed=config.seed,
    )


# --- metrics --------------------------------------------------------------------------------


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


@dataclass(frozen=True)
class RunMetrics:
    """RMS errors over ``t >= t_from_s`` and end values of one run."""

    rms_angle_error_rad: float
    rms_stiffness_error: float  # N m/rad
    rms_estimate_error_rad: float  # Bayes filter (Algorithm 1) vs truth
    rms_deterministic_estimate_error_rad: float  # estimate (15) vs truth
    final_angle_rad: float
    final_pressures: tuple[float, float]  # psi
    max_voltage_v: float
    min_voltage_v: float
    saturated_fraction: float  # share of control steps with a pump at 0 V or 12 V
    t_from_s: float

    def as_dict(self) -> dict[str, object]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def run_metrics(run: JointRun, t_from_s: float = 0.0) -> RunMetrics:
    """RMS tracking and estimation errors from ``t_from_s`` on (the whole run by default)."""
    sel = run.t_s >= t_from_s - 1e-12
    v = run.voltage_v[sel]
    sat = np.any((v <= V_MIN_V + 1e-9) | (v >= V_MAX_V - 1e-9), axis=1)
    return RunMetrics(
        rms_angle_error_rad=_rms((run.theta_des_rad - run.theta_rad)[sel]),
        rms_stiffness_error=_rms((run.k_des_nm_per_rad - run.k_eq_nm_per_rad)[sel]),
        rms_estimate_error_rad=_rms((run.theta_filter_rad - run.theta_rad)[sel]),
        rms_deterministic_estimate_error_rad=_rms((run.theta_det_rad - run.theta_rad)[sel]),
        final_angle_rad=float(run.theta_rad[-1]),
        final_pressures=(float(run.pressure_psi[-1, 0]), float(run.pressure_psi[-1, 1])),
        max_voltage_v=float(v.max()) if v.size else math.nan,
        min_voltage_v=float(v.min()) if v.size else math.nan,
        saturated_fraction=float(sat.mean()) if sat.size else math.nan,
        t_from_s=float(t_from_s),
    )


def settling_time_s(run: JointRun, band_rad: float = math.radians(2.0)) -> float:
    """Last time the angle was outside +-band of the final set-point (s); 0 if never."""
    err = np.abs(run.theta_rad - run.theta_des_rad[-1])
    outside = np.nonzero(err > band_rad)[0]
    return float(run.t_s[outside[-1]]) if outside.size else 0.0
