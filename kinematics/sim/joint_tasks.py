"""Named single-joint tasks (step / sine) with a named controller: what ``laminate simulate``
runs for a one-joint design, and the building block of the reproduction.

Units as in :mod:`kinematics.plant.pouch` (SI, pressure in psi).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

from kinematics.control.controllers import (
    AngleController,
    AngleGains,
    HierarchicalController,
    HierarchicalGains,
    JointController,
    OpenLoopController,
    PressurePIDGains,
    model_pump_map,
    pressure_pid_gains_for,
)
from kinematics.control.estimation import EstimatorParams, estimator_params_for
from kinematics.control.reference import Reference, sine_reference, step_reference
from kinematics.plant.pouch import TABLE2_JOINT, JointParams, feedforward_top_pressure
from kinematics.plant.pump import TABLE2_PUMP, PumpChannelParams, dc_gain_psi_per_v, modes
from kinematics.plant.sensors import DEFAULT_SENSORS, DualSensorParams
from kinematics.sim import defaults
from kinematics.sim.errors import TaskError
from kinematics.sim.joint import (
    Feedback,
    JointRun,
    SimConfig,
    initial_state_for_reference,
    run_metrics,
    settling_time_s,
    simulate_joint,
)
from laminate.joint_physics.units import KPA_PER_PSI

ControllerName = Literal["open-loop", "angle", "hierarchical", "preview"]
TaskName = Literal["step", "sine"]
CONTROLLERS: tuple[str, ...] = ("open-loop", "angle", "hierarchical", "preview")
TASKS: tuple[str, ...] = ("step", "sine")

# Sine amplitude: the thesis does not give it (Table 3, Fig. 10). **Assumption** 30 deg =
# pi/6 rad: under a pure-lag reading Table 3's errors (0.071 rad at 0.25 Hz rising to 0.505 rad
# at 2 Hz, i.e. RMS error ~ A w T / sqrt 2 with saturation to ~A) point to an amplitude of ~0.5 rad.
DEFAULT_AMPLITUDE_RAD = math.radians(defaults.JOINT_SINE_AMPLITUDE_DEG)
STEP_TARGET_RAD = math.radians(defaults.JOINT_STEP_ANGLE_DEG)  # thesis Fig. 12a: x_des = [pi/3, 1]
DEFAULT_STIFFNESS_NM_PER_RAD = defaults.JOINT_STIFFNESS_NM_PER_RAD  # thesis 5.4: constant 1 N m/rad
# start-up excluded from the sine metrics (s): the sine starts with a non-zero rate at rest
SINE_SETTLE_S = 2.0
# default angle fed back by each controller ("none" for a joint without sensors: the reference
# itself, so no feedback acts): chapter 4 used the deterministic estimate (15)
# (thesis 4.1.2); chapter 5 assumes angle and stiffness are observed directly (thesis 5.2)
DEFAULT_FEEDBACK: dict[str, Feedback] = {"open-loop": "true", "angle": "deterministic", "hierarchical": "true", "preview": "true"}


@dataclass(frozen=True)
class Plant:
    """Everything physical about one simulated joint."""

    joint: JointParams = TABLE2_JOINT
    pumps: tuple[PumpChannelParams, PumpChannelParams] = (TABLE2_PUMP, TABLE2_PUMP)
    sensors: DualSensorParams = DEFAULT_SENSORS
    estimator: EstimatorParams | None = None  # default: matched to the sensors
    # where the pump, sensor and estimator values came from, by docs/model.md symbol, where not
    # from Table 2 and the default sensors (:func:`kinematics.sim.design_plant.design_joint_plant`)
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, hash=False)
    sensed: bool = True
    """whether the joint carries angle sensors; without, its controllers feed back nothing (``none``)"""

    def estimator_params(self) -> EstimatorParams:
        return self.estimator if self.estimator is not None else estimator_params_for(self.sensors)


@dataclass(frozen=True)
class JointTask:
    """One run: which controller, which reference, how long."""

    controller: ControllerName = "hierarchical"
    task: TaskName = "step"
    freq_hz: float = defaults.SINE_FREQ_HZ
    amplitude_rad: float = DEFAULT_AMPLITUDE_RAD
    stiffness_nm_per_rad: float = DEFAULT_STIFFNESS_NM_PER_RAD
    step_angle_rad: float = STEP_TARGET_RAD
    duration_s: float = defaults.DURATION_S
    voltages_v: tuple[float, float] = defaults.OPEN_LOOP_VOLTAGES_V  # open loop only
    feedback: Feedback | None = None  # None: DEFAULT_FEEDBACK[controller]
    seed: int = 0
    dt_s: float = 1e-3
    plant_substeps: int = 1
    pressure_noise_std_psi: float = 0.0
    angle_gains: AngleGains = AngleGains()
    hierarchical_gains: HierarchicalGains = HierarchicalGains()
    pressure_gains: PressurePIDGains | None = None  # None: defaults matched to the pump

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise TaskError(f"unknown controller {self.controller!r}; known: {', '.join(CONTROLLERS)}", "controller",
                            self.controller, CONTROLLERS)
        if self.task not in TASKS:
            raise TaskError(f"unknown task {self.task!r}; known: {', '.join(TASKS)}", "task", self.task, TASKS)
        if not self.duration_s > 0:
            raise TaskError("the duration must be positive", "duration_s", self.duration_s, 0.0)
        if self.task == "sine" and not self.freq_hz > 0:
            raise TaskError("the sine frequency must be positive", "freq_hz", self.freq_hz, 0.0)
        if not self.stiffness_nm_per_rad > 0:
            raise TaskError("the stiffness must be positive", "stiffness_nm_per_rad", self.stiffness_nm_per_rad, 0.0)

    @property
    def feedback_used(self) -> Feedback:
        return self.feedback if self.feedback is not None else DEFAULT_FEEDBACK[self.controller]

    @property
    def metric_from_s(self) -> float:
        """Start of the metric window: the whole run for steps, after start-up for sines."""
        return 0.0 if self.task == "step" else min(SINE_SETTLE_S, 0.5 * self.duration_s)


@dataclass(frozen=True)
class TaskResult:
    task: JointTask
    run: JointRun
    metrics: dict[str, Any]
    controller_gains: dict[str, Any]


def check_task(plant: Plant, task: JointTask) -> None:
    """Raise :class:`kinematics.sim.errors.TaskError` when the reference leaves the joint's angle
    range (``parameter``: ``amplitude_deg`` or ``step_angle_deg``, ``limit`` the range, deg)."""
    j = plant.joint
    limits = (math.degrees(j.theta_min_rad), math.degrees(j.theta_max_rad))
    if task.task == "sine":
        lo, hi = -abs(task.amplitude_rad), abs(task.amplitude_rad)
        what = (f"a sine of amplitude {math.degrees(hi):g} deg gives the reference [{math.degrees(lo):.1f}, "
                f"{math.degrees(hi):.1f}] deg, which")
        parameter, value = "amplitude_deg", math.degrees(task.amplitude_rad)
    else:
        lo = hi = task.step_angle_rad
        what = f"the step angle {math.degrees(hi):g} deg"
        parameter, value = "step_angle_deg", math.degrees(task.step_angle_rad)
    if not (j.theta_min_rad < lo and hi < j.theta_max_rad):
        raise TaskError(f"{what} must lie strictly inside the joint limits ({limits[0]:.1f}, {limits[1]:.1f}) deg",
                        parameter, value, limits)


def make_reference(task: JointTask) -> Reference:
    if task.task == "step":
        return step_reference(task.duration_s, task.step_angle_rad, task.stiffness_nm_per_rad, task.dt_s)
    return sine_reference(task.duration_s, task.freq_hz, task.amplitude_rad, task.stiffness_nm_per_rad, 0.0, task.dt_s)


def make_config(plant: Plant, task: JointTask) -> SimConfig:
    """Step: from rest with empty pouches. Sine: in the steady state of the first set-point."""
    cfg = SimConfig(dt_s=task.dt_s, plant_substeps=task.plant_substeps, seed=task.seed,
                    feedback=task.feedback_used, pressure_noise_std_psi=task.pressure_noise_std_psi)
    if task.task == "step" or task.controller == "open-loop":
        return cfg
    if task.controller == "angle":
        p1 = task.angle_gains.p1_star_psi
        p0 = feedforward_top_pressure(plant.joint, p1, 0.0)
        return replace(cfg, initial_pressures_psi=(p0, p1), initial_theta_rad=0.0)
    return replace(cfg, **initial_state_for_reference(plant.joint, 0.0, task.stiffness_nm_per_rad))


def make_controller(plant: Plant, task: JointTask, reference: Reference, config: SimConfig) -> JointController:
    if task.controller == "open-loop":
        return OpenLoopController(*task.voltages_v, dt_s=task.dt_s)
    if task.controller == "angle":
        return AngleController(plant.joint, model_pump_map(plant.pumps), task.angle_gains, task.dt_s)
    low = (
        (task.pressure_gains, task.pressure_gains) if task.pressure_gains is not None
        else (pressure_pid_gains_for(plant.pumps[0]), pressure_pid_gains_for(plant.pumps[1]))
    )
    if task.controller == "hierarchical":
        return HierarchicalController(plant.joint, task.hierarchical_gains, low, task.dt_s)
    p0, p1 = config.initial_pressures_psi
    k0 = plant.joint.c_k0_nm_per_rad_psi * p0 + plant.joint.c_k1_nm_per_rad_psi * p1
    from kinematics.control.preview import PreviewInverseController

    return PreviewInverseController(reference, plant.joint, plant.pumps, task.hierarchical_gains, low,
                                    start=(config.initial_theta_rad, k0), dt_s=task.dt_s)


def controller_gains(task: JointTask, plant: Plant) -> dict[str, Any]:
    if task.controller == "open-loop":
        return {"voltages_v": list(task.voltages_v)}
    if task.controller == "angle":
        return {**asdict(task.angle_gains), "a_p_psi_per_v": model_pump_map(plant.pumps).tolist()}
    low = task.pressure_gains if task.pressure_gains is not None else pressure_pid_gains_for(plant.pumps[0])
    return {"high_level": asdict(task.hierarchical_gains), "low_level": asdict(low)}


def run_joint_task(plant: Plant, task: JointTask, model: Plant | None = None) -> TaskResult:
    """Simulate ``task`` on ``plant``; metrics keyed as in ``laminate simulate --json``.

    ``model`` is what the controller is designed from (feedforward maps, pump inverse, A_p);
    by default the plant itself. Give a different one to test robustness to model error.
    """
    check_task(plant, task)
    if not plant.sensed and task.controller != "open-loop" and task.feedback_used != "none":
        raise TaskError(f"the joint has no angle sensors: its {task.controller} controller has no angle to feed back "
                        f"(feedback {task.feedback_used!r}); run it with feedback 'none' (feedforward through the pressure "
                        "loops) or open loop", "feedback", task.feedback_used, "none")
    ref = make_reference(task)
    cfg = make_config(plant, task)
    ctl = make_controller(model if model is not None else plant, task, ref, cfg)
    run = simulate_joint(ctl, ref, plant.joint, plant.pumps, plant.sensors, plant.estimator_params(), cfg)
    m = run_metrics(run, task.metric_from_s)
    tracks_angle = task.controller != "open-loop"
    tracks_k = task.controller in ("hierarchical", "preview")
    metrics: dict[str, Any] = {
        "rms_angle_error_rad": m.rms_angle_error_rad if tracks_angle else None,
        "rms_stiffness_error": m.rms_stiffness_error if tracks_k else None,
        "rms_estimate_error_rad": m.rms_estimate_error_rad if plant.sensed else None,  # no sensors, no estimate
        "rms_deterministic_estimate_error_rad": m.rms_deterministic_estimate_error_rad if plant.sensed else None,
        "final_angle_rad": m.final_angle_rad,
        "final_pressures_kpa": [p * KPA_PER_PSI for p in m.final_pressures],
        "final_pressures_psi": list(m.final_pressures),
        "final_stiffness_nm_per_rad": float(run.k_eq_nm_per_rad[-1]),
        "max_voltage_v": m.max_voltage_v,
        "min_voltage_v": m.min_voltage_v,
        "saturated_fraction": m.saturated_fraction,
        "metric_window_s": [m.t_from_s, float(run.t_s[-1])],
    }
    if task.task == "step" and tracks_angle:
        metrics["settling_time_s"] = settling_time_s(run)
        metrics["steady_state_error_rad"] = float(task.step_angle_rad - run.theta_rad[-1])
    return TaskResult(task, run, metrics, controller_gains(task, plant))


UNITS: dict[str, str] = {
    "R_m": "ohm", "L_m": "H", "J_m": "kg m^2", "K_t": "N m/A", "K_v": "V s/rad", "b_m": "N m s/rad",
    "R_f": "N s/m^5", "C_f": "m^5/N", "k_p": "psi/(N m)", "J_pm": "kg m^2",
    "c_k0": "N m/(rad psi)", "c_k1": "N m/(rad psi)", "c_b0": "N m s/(rad psi)", "c_b1": "N m s/(rad psi)",
    "theta_min": "rad", "theta_max": "rad", "A_p": "psi/V", "V_min": "V", "V_max": "V",
    "ct1": "V/rad", "ct2": "V", "cb1": "V/rad", "cb2": "V", "S_V0": "V^2", "S_V1": "V^2", "S_W": "rad^2",
    "pump_natural_frequency": "rad/s", "pump_damping_ratio": "1", "channel_time_constant": "s",
    "sensor_compression_slope_top": "V/rad", "sensor_compression_slope_bottom": "V/rad",
    "sensor_noise_std_top": "V", "sensor_noise_std_bottom": "V",
    "sensor_hysteresis_top": "rad", "sensor_hysteresis_bottom": "rad",
    "pressure_noise_std": "psi", "control_period": "s",
}

UNIT_SYSTEM = "SI (rad, s, N m, kg m^2, V, A, ohm, H, m^5/N) with pressure in psi"


def plant_params(plant: Plant, task: JointTask | None = None) -> dict[str, Any]:
    """Every physical parameter, keyed by docs/model.md symbols, with units and sources."""
    pumps = plant.pumps
    pump_syms = [p.as_symbols() for p in pumps]
    out: dict[str, Any] = {}
    for key in pump_syms[0]:
        a, b = pump_syms[0][key], pump_syms[1][key]
        out[key] = a if a == b else [a, b]
    out.update(plant.joint.as_symbols())
    md = [modes(p) for p in pumps]
    for key, value in (("pump_natural_frequency", [m.pump_natural_frequency_rad_s for m in md]),
                       ("pump_damping_ratio", [m.pump_damping_ratio for m in md]),
                       ("channel_time_constant", [m.channel_time_constant_s for m in md])):
        out[key] = value[0] if value[0] == value[1] else value
    out["A_p"] = model_pump_map(pumps).tolist()
    out["V_min"], out["V_max"] = 0.0, 12.0
    out.update(plant.sensors.as_symbols())
    out.update(plant.estimator_params().as_symbols())
    if task is not None:
        out["pressure_noise_std"] = task.pressure_noise_std_psi
        out["control_period"] = task.dt_s
    sources = {
        "R_m": "Table 2", "L_m": "Table 2", "J_m": "Table 2", "K_t": "Table 2",
        "K_v": "Table 2 (used as back-EMF constant, V s/rad)", "R_f": "Table 2", "C_f": "Table 2", "k_p": "Table 2",
        "b_m": "assumption: 1 N m s/rad makes the DC gain 0.2 psi/V = A_p[0,0] of eq (7)",
        "A_p": "identified on the model by the thesis's 0.3 V sweep (eq 7)",
        "ct1": "assumption (sensor model)", "ct2": "assumption", "cb1": "assumption", "cb2": "assumption",
        "S_V0": "noise + hysteresis variance of the simulated sensor", "S_V1": "noise + hysteresis variance",
        "S_W": "assumption (1 deg)^2 unless calibrated",
        "V_min": "thesis 5.2", "V_max": "thesis 5.2",
    }
    sources.update(dict(plant.joint.sources))
    sources.update(dict(plant.sources))
    out["units"] = {k: UNITS[k] for k in out if k in UNITS}
    out["unit_system"] = UNIT_SYSTEM
    out["sources"] = sources
    return out


def gain_summary(plant: Plant) -> str:
    """One line on the pump for messages."""
    md = modes(plant.pumps[0])
    return (f"pump DC gain {dc_gain_psi_per_v(plant.pumps[0]):.3g} psi/V, natural frequency "
            f"{md.pump_natural_frequency_rad_s / (2 * math.pi):.2f} Hz, damping {md.pump_damping_ratio:.2f}")
