"""Reproduce the thesis's single-joint experiments in simulation, then beat them.

:func:`run_reproduction` computes everything (no I/O) into a typed
:class:`~kinematics.studies.results.Reproduction`; :mod:`kinematics.studies.claims` reads its
conclusions and :func:`kinematics.studies.report.write_report` writes the plots,
``results.json`` and ``report.md``. Experiments:

- chapter 3: the estimator comparison (deterministic (15) vs Algorithm 1) on an open-loop
  pressure sweep, with the filter's model identified from a separate calibration sweep;
- chapter 4: the angle controller at 0.1 and 2 Hz (thesis Fig. 10);
- chapter 5: the step to [pi/3, 1] (Fig. 12a) and Table 3 (0.25-2 Hz at 1 N m/rad);
- beyond: the preview inverse-dynamics controller beside chapter 5, and the voltage-limited
  floor from a constrained optimal-control solve.

Units as in :mod:`kinematics.plant.pouch` (SI, pressure in psi).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from kinematics.control.controllers import AngleGains, HierarchicalGains
from kinematics.control.estimation import EstimatorParams, bayes_estimate, calibrate_estimator
from kinematics.control.preview import PreviewInverseController
from kinematics.control.reference import sine_reference, step_reference
from kinematics.plant.pouch import JointParams, equilibrium_angle
from kinematics.plant.pump import dc_gain_psi_per_v
from kinematics.sim.floor import FloorResult, voltage_limited_floor
from kinematics.sim.joint import JointRun, SimConfig, run_metrics, simulate_joint
from kinematics.sim.joint_tasks import STEP_TARGET_RAD, JointTask, Plant, TaskResult, make_config, plant_params, run_joint_task
from kinematics.studies.results import (
    AngleControlRun,
    Calibration,
    EstimatorComparison,
    FloorPoint,
    GainSweepPoint,
    PreviewComparison,
    ReproduceSettings,
    Reproduction,
    StepCase,
    StepResult,
    Table3Row,
)

# A step run counts as settled only if it then stays inside the settling band for at least this
# long before the run ends (s): a swinging link passes through the band without settling.
SETTLED_HOLD_S = 0.5

# Pressure transducer noise for the hardware-like experiments (ch. 3, 4), psi: the 15 psi
# Honeywell ABP sensor (thesis 2.2) read by the ATmega2560's 10-bit ADC over 10-90 % of its span
# quantises at ~0.018 psi, i.e. ~0.005 psi RMS. **Assumption.**
HARDWARE_PRESSURE_NOISE_PSI = 0.005


class SweepVoltageController:
    """Open-loop sweep of thesis 3.1: V0 = mid - amp cos(2 pi f t), V1 constant (V)."""

    __slots__ = ("dt_s", "f_hz", "mid_v", "amp_v", "v1_v", "pressure_demand_psi")

    def __init__(self, f_hz: float, mid_v: float, amp_v: float, v1_v: float, dt_s: float = 1e-3) -> None:
        self.dt_s, self.f_hz, self.mid_v, self.amp_v, self.v1_v = dt_s, f_hz, mid_v, amp_v, v1_v
        self.pressure_demand_psi = (math.nan, math.nan)

    def reset(self) -> None:
        pass

    def step(self, t_s: float, *_: float) -> tuple[float, float]:
        return self.mid_v - self.amp_v * math.cos(2.0 * math.pi * self.f_hz * t_s), self.v1_v

    def state(self) -> dict[str, Any]:
        return {}


def mismatched_plant(plant: Plant, error: float) -> Plant:
    """The plant with every identified value off by ``error`` in the unfavourable-looking mix:
    c0 up, c1 down, link inertia and damping up, pump friction up, pump pressure constant down."""
    j = plant.joint
    joint = replace(j, c_k0_nm_per_rad_psi=j.c_k0_nm_per_rad_psi * (1 + error),
                    c_k1_nm_per_rad_psi=j.c_k1_nm_per_rad_psi * (1 - error),
                    c_b0_nms_per_rad_psi=j.c_b0_nms_per_rad_psi * (1 + error),
                    c_b1_nms_per_rad_psi=j.c_b1_nms_per_rad_psi * (1 + error),
                    inertia_kg_m2=j.inertia_kg_m2 * (1 + error))
    pumps = tuple(replace(p, b_m_nms_per_rad=p.b_m_nms_per_rad * (1 + error), k_p_psi_per_nm=p.k_p_psi_per_nm * (1 - error))
                  for p in plant.pumps)
    return replace(plant, joint=joint, pumps=pumps)  # type: ignore[arg-type]


def settled(settling_time_s: float, duration_s: float) -> bool:
    """Whether a step run settled: inside its band for the last :data:`SETTLED_HOLD_S` at least."""
    return settling_time_s <= duration_s - SETTLED_HOLD_S


def _sine_task(settings: ReproduceSettings, controller: str, f: float, **kw: Any) -> JointTask:
    dur = settings.settle_s + settings.periods / f
    return JointTask(controller=controller, task="sine", freq_hz=f, amplitude_rad=settings.amplitude_rad,  # type: ignore[arg-type]
                     stiffness_nm_per_rad=settings.stiffness_nm_per_rad, duration_s=dur, seed=settings.seed, **kw)


def _rms_deg(error_rad: np.ndarray) -> float:
    return math.degrees(float(np.sqrt(np.mean(error_rad**2))))


def estimator_experiment(plant: Plant, s: ReproduceSettings) -> tuple[EstimatorComparison, JointRun]:
    """Chapter 3: the estimators on an open-loop sweep, the filter identified on another one."""
    joint = plant.joint
    p0_start = dc_gain_psi_per_v(plant.pumps[0]) * (s.sweep_v0_mid_v - s.sweep_v0_amp_v)
    p1 = dc_gain_psi_per_v(plant.pumps[1]) * s.sweep_v1_v
    ctl = SweepVoltageController(s.sweep_freq_hz, s.sweep_v0_mid_v, s.sweep_v0_amp_v, s.sweep_v1_v)
    ref = step_reference(s.sweep_duration_s, 0.0, 0.0)
    cfg = SimConfig(initial_pressures_psi=(p0_start, p1), initial_theta_rad=equilibrium_angle(joint, p0_start, p1),
                    pressure_noise_std_psi=HARDWARE_PRESSURE_NOISE_PSI)
    cal = simulate_joint(ctl, ref, joint, plant.pumps, plant.sensors, None, replace(cfg, seed=s.seed + 1))

    def calibrated(model: JointParams) -> EstimatorParams:
        return calibrate_estimator(model, cal.theta_rad, cal.pressure_meas_psi[:, 0], cal.pressure_meas_psi[:, 1],
                                   cal.sensor_v[:, 0], cal.sensor_v[:, 1])

    est = calibrated(joint)
    ev = simulate_joint(ctl, ref, joint, plant.pumps, plant.sensors, est, replace(cfg, seed=s.seed + 2))
    m = run_metrics(ev)
    # the same data through a filter whose motion model has c0 off by c0_model_error
    wrong = replace(joint, c_k0_nm_per_rad_psi=joint.c_k0_nm_per_rad_psi * (1.0 + s.c0_model_error))
    est_w = calibrated(wrong)
    pm, sv = ev.pressure_meas_psi, ev.sensor_v
    fil_w = np.array([bayes_estimate(est_w, wrong, pm[i, 0], pm[i, 1], sv[i, 0], sv[i, 1]) for i in range(ev.t_s.size)])
    pred = np.array([equilibrium_angle(joint, pm[i, 0], pm[i, 1]) for i in range(ev.t_s.size)])
    calibration = Calibration(est.s_w_rad2, est.s_v0_v2, est.s_v1_v2, est.ct1_v_per_rad, est.ct2_v, est.cb1_v_per_rad,
                              est.cb2_v, est_w.s_w_rad2)
    comparison = EstimatorComparison(
        deterministic_rms_deg=math.degrees(m.rms_deterministic_estimate_error_rad),
        filter_rms_deg=math.degrees(m.rms_estimate_error_rad),
        mismatched_filter_rms_deg=_rms_deg(fil_w - ev.theta_rad),
        prediction_rms_deg=_rms_deg(pred - ev.theta_rad),
        c0_model_error=s.c0_model_error,
        calibration=calibration,
    )
    return comparison, ev


def _max_abs_deg(run: JointRun) -> float:
    return math.degrees(float(np.max(np.abs(run.theta_rad))))


def chapter4_experiment(plant: Plant, s: ReproduceSettings, runs: dict[str, JointRun]
                        ) -> tuple[tuple[AngleControlRun, ...], tuple[GainSweepPoint, ...]]:
    """Chapter 4: angle control with either estimate fed back and hardware-like pressure noise,
    then a sweep of its gain at the first frequency."""
    ch4 = []
    for f in s.ch4_freqs_hz:
        for fb in ("deterministic", "filter"):
            task = JointTask(controller="angle", task="sine", freq_hz=f, amplitude_rad=s.amplitude_rad,
                             duration_s=s.settle_s + s.ch4_periods / f, feedback=fb, seed=s.seed,
                             pressure_noise_std_psi=HARDWARE_PRESSURE_NOISE_PSI)
            res = run_joint_task(plant, task)
            if fb == "deterministic":
                runs[f"ch4_{f:g}Hz"] = res.run
            estimate = "rms_deterministic_estimate_error_rad" if fb == "deterministic" else "rms_estimate_error_rad"
            ch4.append(AngleControlRun(f, fb, math.degrees(res.metrics["rms_angle_error_rad"]),
                                       math.degrees(res.metrics[estimate]), _max_abs_deg(res.run)))
    sweep = []
    f = s.ch4_freqs_hz[0]
    for kp in s.ch4_kp_sweep:
        task = JointTask(controller="angle", task="sine", freq_hz=f, amplitude_rad=s.amplitude_rad,
                         duration_s=s.settle_s + s.ch4_periods / f, seed=s.seed,
                         pressure_noise_std_psi=HARDWARE_PRESSURE_NOISE_PSI, angle_gains=replace(AngleGains(), kp_psi_per_rad=kp))
        res = run_joint_task(plant, task)
        sweep.append(GainSweepPoint(kp, f, math.degrees(res.metrics["rms_angle_error_rad"]), _max_abs_deg(res.run)))
    return tuple(ch4), tuple(sweep)


STEP_CASES = (
    (StepCase.CHAPTER5, "hierarchical", HierarchicalGains()),
    (StepCase.NO_ANGLE_DERIVATIVE, "hierarchical", replace(HierarchicalGains(), kd_theta_psi_s_per_rad=0.0)),
    (StepCase.PREVIEW, "preview", HierarchicalGains()),
)


def step_experiment(plant: Plant, s: ReproduceSettings, runs: dict[str, JointRun]) -> tuple[StepResult, ...]:
    """Chapter 5's step to [pi/3, 1] (Fig. 12a), with and without the angle-derivative term, and
    the preview controller on it."""
    out = []
    for case, controller, gains in STEP_CASES:
        task = JointTask(controller=controller, task="step", step_angle_rad=STEP_TARGET_RAD,  # type: ignore[arg-type]
                         stiffness_nm_per_rad=s.stiffness_nm_per_rad, duration_s=s.step_duration_s, seed=s.seed,
                         hierarchical_gains=gains)
        res = run_joint_task(plant, task)
        if case is StepCase.CHAPTER5:
            runs["step"] = res.run
        if case is StepCase.PREVIEW:
            runs["step_preview"] = res.run
        m = res.metrics
        out.append(StepResult(
            case, m["settling_time_s"], settled(m["settling_time_s"], s.step_duration_s),
            overshoot_rad=float(np.max(res.run.theta_rad) - STEP_TARGET_RAD), final_error_rad=m["steady_state_error_rad"],
            final_stiffness_error=float(s.stiffness_nm_per_rad - res.run.k_eq_nm_per_rad[-1]),
            rms_angle_error_rad=m["rms_angle_error_rad"], saturated_fraction=m["saturated_fraction"],
        ))
    return tuple(out)


Sine = Callable[..., TaskResult]


def table3_experiment(s: ReproduceSettings, sine: Sine, runs: dict[str, JointRun]) -> tuple[Table3Row, ...]:
    """Table 3: the chapter 5 controller on sines at constant stiffness."""
    rows = []
    for f in s.table3_freqs_hz:
        res = sine("hierarchical", f)
        runs[f"ch5_{f:g}Hz"] = res.run
        m = res.metrics
        rows.append(Table3Row(f, m["rms_angle_error_rad"], m["rms_stiffness_error"], m["max_voltage_v"],
                              math.degrees(m["rms_deterministic_estimate_error_rad"]), math.degrees(m["rms_estimate_error_rad"])))
    return tuple(rows)


def _comparison(f: float, r5: TaskResult, rp: TaskResult, robust: bool) -> PreviewComparison:
    return PreviewComparison(f, r5.metrics["rms_angle_error_rad"], r5.metrics["rms_stiffness_error"],
                             rp.metrics["rms_angle_error_rad"], rp.metrics["rms_stiffness_error"],
                             rp.metrics["max_voltage_v"], rp.metrics["min_voltage_v"], rp.metrics["saturated_fraction"], robust)


def beyond_experiment(plant: Plant, s: ReproduceSettings, sine: Sine, runs: dict[str, JointRun]
                      ) -> tuple[tuple[PreviewComparison, ...], tuple[PreviewComparison, ...]]:
    """The preview controller beside chapter 5, on the nominal plant and on a mismatched one
    (both controllers designed on the nominal values)."""
    beyond = []
    for f in s.beyond_freqs_hz:
        r5, rp = sine("hierarchical", f), sine("preview", f)
        runs[f"preview_{f:g}Hz"] = rp.run
        runs.setdefault(f"ch5_{f:g}Hz", r5.run)
        beyond.append(_comparison(f, r5, rp, robust=False))
    robust = []
    wrong_plant = mismatched_plant(plant, s.model_error)
    for f in s.robust_freqs_hz:
        r5 = run_joint_task(wrong_plant, _sine_task(s, "hierarchical", f), model=plant)
        rp = run_joint_task(wrong_plant, _sine_task(s, "preview", f), model=plant)
        robust.append(_comparison(f, r5, rp, robust=True))
    return tuple(beyond), tuple(robust)


def floor_experiment(plant: Plant, s: ReproduceSettings) -> tuple[tuple[FloorPoint, ...], dict[float, FloorResult]]:
    """The voltage-limited floor at each floor frequency, warm-started from the preview controller."""
    points, floors = [], {}
    for f in s.floor_freqs_hz:
        dur = s.floor_lead_s + s.floor_periods / f
        ref = sine_reference(dur, f, s.amplitude_rad, s.stiffness_nm_per_rad)
        cfg = make_config(plant, replace(_sine_task(s, "preview", f), duration_s=dur))
        # warm start: the preview controller's voltages averaged onto the coarse grid
        p0, p1 = cfg.initial_pressures_psi
        k0 = plant.joint.c_k0_nm_per_rad_psi * p0 + plant.joint.c_k1_nm_per_rad_psi * p1
        prev = simulate_joint(PreviewInverseController(ref, plant.joint, plant.pumps, start=(cfg.initial_theta_rad, k0)),
                              ref, plant.joint, plant.pumps, plant.sensors, plant.estimator_params(), cfg)
        r = round(s.floor_coarse_dt_s / cfg.dt_s)
        nseg = math.ceil((ref.t_s.size - 1) / r)
        warm = np.array([prev.voltage_v[i * r:(i + 1) * r].mean(axis=0) for i in range(nseg)])
        fl = voltage_limited_floor(ref, cfg, plant.joint, plant.pumps, t_from_s=s.floor_lead_s,
                                   coarse_dt_s=s.floor_coarse_dt_s, solve_dt_s=cfg.dt_s,
                                   iterations=s.floor_iterations, initial_voltage_v=warm)
        pm = run_metrics(prev, s.floor_lead_s)
        floors[f] = fl
        points.append(FloorPoint(f, fl.rms_angle_error_rad, fl.rms_stiffness_error, pm.rms_angle_error_rad,
                                 pm.rms_stiffness_error, float(fl.voltage_v.max()), float(fl.voltage_v.min()), fl.iterations))
    return tuple(points), floors


def run_reproduction(plant: Plant = Plant(), settings: ReproduceSettings = ReproduceSettings()) -> Reproduction:
    """Run every experiment. Deterministic for a given ``settings.seed``."""
    s = settings
    runs: dict[str, JointRun] = {}
    timings: dict[str, float] = {}
    sines: dict[tuple[str, float], TaskResult] = {}

    def sine(controller: str, f: float) -> TaskResult:
        """The nominal plant on the settings' sine: run once, however many experiments show it."""
        if (controller, f) not in sines:
            sines[controller, f] = run_joint_task(plant, _sine_task(s, controller, f))
        return sines[controller, f]

    t0 = time.perf_counter()
    estimator, runs["estimator"] = estimator_experiment(plant, s)
    timings["estimator"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    ch4, ch4_kp = chapter4_experiment(plant, s, runs)
    timings["chapter4"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    step = step_experiment(plant, s, runs)
    table3 = table3_experiment(s, sine, runs)
    timings["chapter5"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    beyond, robust = beyond_experiment(plant, s, sine, runs)
    timings["beyond"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    floor, floors = floor_experiment(plant, s)
    timings["floor"] = time.perf_counter() - t0
    return Reproduction(s, plant_params(plant), estimator, ch4, ch4_kp, step, table3, beyond, robust, floor,
                        runs, floors, timings)
