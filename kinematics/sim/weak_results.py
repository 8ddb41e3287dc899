"""Warnings where a simulated (or bench) run's numbers are weak: the task moves faster than a
joint's closed loop can follow, or the run misses it by more than a tenth of its amplitude.

A joint's closed-loop bandwidth is where :mod:`kinematics.control.design` places its angle loop's
dominant poles (``target_bandwidth_hz``: the pressure loop's crossover / 12, lower where the
torque authority binds), designed for the run's plant whatever controller the run uses.

Each warning is a JSON-ready dict ``{"kind", "joint", "message", ...}``; ``laminate simulate`` and
``laminate run`` print them and write them under ``warnings``. Angles rad, frequencies Hz.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from kinematics.control.design import design_angle_loop, design_pressure_loop
from kinematics.plant.pouch import stiffness_angle_feedforward
from kinematics.plant.pump import V_MAX_V, V_MIN_V, PumpChannelParams, sustained_pressure_psi
from kinematics.sim.chain import ChainRun, controller_bank
from kinematics.sim.design_plant import ChainModel
from kinematics.sim.joint_tasks import JointTask, Plant, TaskResult

# The task's frequency content, per joint: the frequency below which this share of the desired
# path's power (mean removed, over the tracking window) lies. 95 % puts a sine or a circle at its
# own frequency and a minimum-jerk move at the few hertz its smooth ends take.
POWER_SHARE = 0.95
# A path whose swing is below this moves too little to have a frequency worth comparing, rad.
STILL_RAD = 1e-4
# A run whose RMS error is more than this share of the task's amplitude is flagged.
ERROR_SHARE = 0.1
# Pumps at 0 or 12 V for more than this share of the window: the likely cause is saturation.
SATURATED_SHARE = 0.25
# An estimate off by more than this share of the tracking error: the likely cause is the estimate.
ESTIMATE_SHARE = 0.5

Warning = dict[str, Any]


def task_frequency_hz(t_s: np.ndarray, q_rad: np.ndarray) -> np.ndarray:
    """Per column of ``q_rad`` (T x n, sampled at ``t_s``): the frequency below which
    :data:`POWER_SHARE` of its power lies, Hz; 0 for a path that does not move (a step's hold)."""
    q = np.atleast_2d(np.asarray(q_rad, dtype=float).T).T
    if q.shape[0] < 4:
        return np.zeros(q.shape[1])
    dt = float(t_s[1] - t_s[0])
    swing = q - q.mean(axis=0)
    power = np.abs(np.fft.rfft(swing, axis=0)) ** 2
    freqs = np.fft.rfftfreq(q.shape[0], dt)
    out = np.zeros(q.shape[1])
    for i in range(q.shape[1]):
        if np.ptp(q[:, i]) < STILL_RAD:
            continue
        share = np.cumsum(power[:, i]) / power[:, i].sum()
        out[i] = float(freqs[int(np.searchsorted(share, POWER_SHARE))])
    return out


def bandwidth_warnings(names: Sequence[str], task_hz: np.ndarray, bandwidth_hz: Sequence[float | None],
                       what: str = "closed-loop bandwidth (its angle loop's dominant poles)") -> list[Warning]:
    """One warning per joint whose task moves faster than its ``bandwidth_hz`` (None: not known)."""
    out = []
    for name, f, b in zip(names, task_hz, bandwidth_hz, strict=True):
        if b is not None and f > b:
            out.append({"kind": "bandwidth", "joint": name, "task_hz": float(f), "bandwidth_hz": float(b),
                        "message": f"joint {name!r}: the task moves at {f:.3g} Hz, above its {what} of {b:.3g} Hz: "
                                   "expect lag and a smaller swing than asked"})
    return out


def amplitude(path: np.ndarray, start: np.ndarray, points: bool = False) -> float:
    """The task's amplitude over the window: for joint paths (T x n) the largest half swing of any
    joint; for tip paths (``points``, T x 3) the farthest the tip goes from its mean (a circle's
    radius). A path that holds still (a step) is as large as its distance from ``start``."""
    path = np.atleast_2d(np.asarray(path, dtype=float).T).T
    if not path.size:
        return 0.0
    if points:
        size = float(np.max(np.linalg.norm(path - path.mean(axis=0), axis=1)))
        return size if size > STILL_RAD else float(np.max(np.linalg.norm(path - np.asarray(start, dtype=float), axis=1)))
    half = float(np.max(np.ptp(path, axis=0))) / 2.0
    return half if half > STILL_RAD else float(np.max(np.abs(path - np.asarray(start, dtype=float))))


def saturated_share(voltage_v: np.ndarray) -> float:
    """Share of the samples at which any pump sits at 0 or 12 V."""
    v = np.asarray(voltage_v, dtype=float).reshape(len(voltage_v), -1)
    return float(np.mean(np.any((v <= V_MIN_V + 1e-9) | (v >= V_MAX_V - 1e-9), axis=1))) if v.size else 0.0


def likely_cause(bandwidth: list[Warning], saturated: float, estimate_error: float | None, error: float,
                 unsensed: Sequence[str], slowest_channel_s: float) -> str:
    """The likeliest reason a run missed its task, from what the run and its design say."""
    if bandwidth:
        slow = ", ".join(f"{w['joint']!r} ({w['bandwidth_hz']:.3g} Hz)" for w in bandwidth)
        return f"the task is faster than the closed loop of {slow}: slow it down"
    if unsensed:
        return f"joint(s) {', '.join(map(repr, unsensed))} carry no angle sensors: nothing corrects their open-loop error"
    if saturated > SATURATED_SHARE:
        return (f"the pumps sit at 0 or 12 V {100 * saturated:.0f} % of the time: the task asks more pressure, or asks it "
                "faster, than they give")
    if estimate_error is not None and estimate_error > ESTIMATE_SHARE * error:
        return f"the estimate is off by {estimate_error:.3g} rad RMS: the controllers follow a wrong angle"
    return (f"the loops lag the task (the slowest channel's R_f C_f is {slowest_channel_s:.3g} s): a slower task, "
            "or shorter channels")


def error_warning(rms_error: float, task_amplitude: float, unit: str, cause: str) -> list[Warning]:
    """A warning when ``rms_error`` is more than :data:`ERROR_SHARE` of ``task_amplitude``."""
    if not (task_amplitude > 0.0 and math.isfinite(rms_error)) or rms_error <= ERROR_SHARE * task_amplitude:
        return []
    share = rms_error / task_amplitude
    return [{"kind": "error", "joint": None, "rms_error": rms_error, "amplitude": task_amplitude, "unit": unit,
             "message": f"the run misses its task by {rms_error:.3g} {unit} RMS, {100 * share:.0f} % of its "
                        f"{task_amplitude:.3g} {unit} amplitude (more than {100 * ERROR_SHARE:.0f} %); likely cause: {cause}"}]


def sensing_warnings(names: Sequence[str], unsensed: Sequence[str]) -> list[Warning]:
    """One note per joint without angle sensors: it runs open loop on its angle."""
    return [{"kind": "sensing", "joint": name,
             "message": f"joint {name!r} has no angle sensors (sensor faces: []): it gets no estimator and runs open loop "
                        "on its angle (the pressures its feedforward asks for, held by the pressure loops)"}
            for name in names if name in unsensed]


def task_warnings(names: Sequence[str], task_hz: np.ndarray, bandwidth_hz: Sequence[float | None], error: float,
                  size: float, unit: str, saturated: float, estimate_error: float | None, angle_error_rad: float,
                  unsensed: Sequence[str], slowest_channel_s: float) -> list[Warning]:
    """The bandwidth warnings of every joint, then the error warning with its likely cause."""
    bandwidth = bandwidth_warnings(names, task_hz, bandwidth_hz)
    cause = likely_cause(bandwidth, saturated, estimate_error, angle_error_rad, unsensed, slowest_channel_s)
    return bandwidth + error_warning(error, size, unit, cause)


def chain_warnings(model: ChainModel, run: ChainRun) -> list[Warning]:
    """Every warning of a chain run: its joints without sensors, each joint whose task is faster
    than its angle loop's closed-loop bandwidth (:mod:`kinematics.control.design`; designed for the
    run's plant when the run's controller is not the model-based one), and an RMS error over
    :data:`ERROR_SHARE` of the task's amplitude with its likely cause. Open loop tracks nothing."""
    names = run.joint_names
    unsensed = [n for n, blind in zip(names, model.unsensed(), strict=True) if blind]
    out = sensing_warnings(names, unsensed)
    if run.config.controller == "open-loop":
        return out
    traj = run.trajectory
    window = traj.tracking
    gains = (run.gains if run.config.controller == "model-based"
             else controller_bank(model, traj, replace(run.config, controller="model-based")).gains_report())
    metrics = run.metrics()
    if traj.tip_m is not None:
        error, unit = metrics["rms_tip_error_mm"], "mm"
        size = amplitude(traj.tip_m[window] * 1e3, run.tip_m[0] * 1e3, points=True)
    else:
        error, unit = metrics["rms_angle_error_rad"], "rad"
        size = amplitude(traj.q_rad[window], run.q_rad[0])
    return out + task_warnings(names, task_frequency_hz(traj.t_s[window], traj.q_rad[window]), angle_bandwidths_hz(gains),
                               error, size, unit, saturated_share(run.voltage_v[window]), metrics["rms_estimate_error_rad"],
                               metrics["rms_angle_error_rad"], unsensed, slowest_channel_s(model.pumps))


def angle_bandwidths_hz(gains: dict[str, Any]) -> list[float | None]:
    """Each joint's angle-loop poles from a model-based bank's gains report, Hz (None: no loop)."""
    return [joint.get("angle_loop", {}).get("target_bandwidth_hz") for joint in gains["joints"].values()]


def slowest_channel_s(pumps: Sequence[Sequence[PumpChannelParams]]) -> float:
    """The longest pump-channel time constant R_f C_f of the joints' pumps, s."""
    return max(p.channel_time_constant_s for pair in pumps for p in pair)


def joint_bandwidth_hz(plant: Plant, stiffness_nm_per_rad: float, dt_s: float) -> float:
    """The single joint's closed-loop angle bandwidth as :mod:`kinematics.control.design` places it
    on this plant (the chain's model-based loops, whatever controller runs), Hz."""
    j = plant.joint
    p0, p1 = stiffness_angle_feedforward(j, 0.5 * (j.theta_min_rad + j.theta_max_rad), stiffness_nm_per_rad)
    loops = [design_pressure_loop(pump, dt_s) for pump in plant.pumps]
    slow = min(range(2), key=lambda i: loops[i].report.crossover_hz or math.inf)
    p_max = sustained_pressure_psi(plant.pumps)
    authority = 0.25 * (j.c_k0_nm_per_rad_psi + j.c_k1_nm_per_rad_psi) * p_max * (j.theta_max_rad - j.theta_min_rad)
    angle = design_angle_loop(j.inertia_kg_m2, stiffness_nm_per_rad, j.c_b0_nms_per_rad_psi * p0 + j.c_b1_nms_per_rad_psi * p1,
                              plant.pumps[slow], loops[slow], dt_s, authority)
    return angle.target_bandwidth_hz


def joint_warnings(plant: Plant, task: JointTask, result: TaskResult) -> list[Warning]:
    """Every warning of a single-joint run (as :func:`chain_warnings`)."""
    out = [] if plant.sensed else sensing_warnings(["joint"], ["joint"])
    if task.controller == "open-loop":
        return out
    run = result.run
    window = run.t_s >= task.metric_from_s - 1e-12
    metrics = result.metrics
    error = metrics["rms_angle_error_rad"]
    estimate = metrics["rms_estimate_error_rad"] if task.feedback_used in ("deterministic", "filter") else None
    return out + task_warnings(["joint"], task_frequency_hz(run.t_s[window], run.theta_des_rad[window, None]),
                               [joint_bandwidth_hz(plant, task.stiffness_nm_per_rad, task.dt_s)], error,
                               amplitude(run.theta_des_rad[window, None], run.theta_rad[:1]), "rad",
                               metrics["saturated_fraction"], estimate, error, [] if plant.sensed else ["joint"],
                               slowest_channel_s([plant.pumps]))
