"""What ``laminate run`` asks of the robot: a voltage program, or a task (the simulators' step and
sine) tracked by the controller bank, and how well it was tracked."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from kinematics.bench.control import PathTorques, make_bank
from kinematics.bench.log import Log
from kinematics.bench.model import BenchModel
from kinematics.bench.program import Program
from kinematics.bench.runner import CommandSource, ProgramSource, TaskSource
from kinematics.control.reference import sine_reference, step_reference
from kinematics.sim.chain_tasks import sine_task, step_task
from kinematics.sim.design_plant import DEFAULT_STIFFNESS_FRACTION

BenchTaskName = Literal["step", "sine"]
# As laminate simulate: a sine's first seconds (the joint leaving rest) are not tracked
SETTLE_S = 2.0
# A task starts from the pumps off. Before it, the joint is brought to the task's first set-point
# by raising the desired stiffness from LEAD_IN_FROM of its value by a minimum-jerk ramp over
# LEAD_IN_RAMP_S and holding it to LEAD_IN_S (the simulator starts a sine in that steady state;
# a step from empty pouches through the link's delay overshoots a limit). Not tracked.
LEAD_IN_S = 3.0
LEAD_IN_RAMP_S = 2.0
LEAD_IN_FROM = 0.05
REFERENCE_DT_S = 1e-3  # the task is sampled at the simulators' 1 kHz and read at the loop's instants


@dataclass(frozen=True)
class BenchTask:
    kind: BenchTaskName
    controller: str
    """the bank's: model-based or hierarchical"""
    estimator: str
    """the bank's: kalman or bayes"""
    amplitude_rad: float
    """sine amplitude or step angle"""
    freq_hz: float
    stiffness_nm_per_rad: tuple[float, ...]
    """per joint"""


def default_stiffness(model: BenchModel, p_max_psi: np.ndarray) -> np.ndarray:
    """As the chain simulator: a fraction of the most the weaker pouch gives, N m/rad per joint."""
    weaker = np.minimum(model.actuators.c_k0_nm_per_rad_psi, model.actuators.c_k1_nm_per_rad_psi)
    return DEFAULT_STIFFNESS_FRACTION * weaker * p_max_psi


def task_path(model: BenchModel, task: BenchTask, duration_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(theta_des (T, n), k_des (T, n)) at 1 kHz: the lead-in, then the simulators' reference of
    the task (single joint: thesis Table 3's sine or Fig. 12a's step; chain: per-joint sines out of
    phase, or every joint's step)."""
    k = np.asarray(task.stiffness_nm_per_rad, dtype=float)
    if model.single:
        ref = (sine_reference(duration_s, task.freq_hz, task.amplitude_rad, float(k[0]), 0.0, REFERENCE_DT_S)
               if task.kind == "sine" else step_reference(duration_s, task.amplitude_rad, float(k[0]), REFERENCE_DT_S))
        theta, stiffness = ref.theta_rad[:, None], ref.k_nm_per_rad[:, None]
    else:
        amplitude = np.full(len(model.names), task.amplitude_rad)
        trajectory = (sine_task(model.chain, duration_s, REFERENCE_DT_S, amplitude, task.freq_hz, k) if task.kind == "sine"
                      else step_task(model.chain, duration_s, REFERENCE_DT_S, amplitude, k))
        theta, stiffness = trajectory.q_rad, trajectory.k_nm_per_rad
    lead = np.arange(round(LEAD_IN_S / REFERENCE_DT_S)) * REFERENCE_DT_S
    s = np.minimum(lead / LEAD_IN_RAMP_S, 1.0)[:, None]
    ramp = LEAD_IN_FROM + (1.0 - LEAD_IN_FROM) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    return np.vstack([np.repeat(theta[:1], lead.size, axis=0), theta]), np.vstack([stiffness[:1] * ramp, stiffness])


def make_source(model: BenchModel, program: Program | None, task: BenchTask | None, duration_s: float | None,
                estimator: str = "kalman") -> CommandSource:
    """The command source of a run: a program (for its duration, or ``duration_s``) or a task."""
    if program is not None:
        bank = make_bank(model, "none", estimator, np.ones(len(model.names)))
        torques = PathTorques(model, np.zeros((3, len(model.names))), REFERENCE_DT_S)
        source = ProgramSource(program, bank, torques.weight)
        if duration_s is not None:
            source.duration_s = min(duration_s, source.duration_s)
        return source
    assert task is not None and duration_s is not None
    theta, k = task_path(model, task, duration_s)
    bank = make_bank(model, task.controller, task.estimator, np.asarray(task.stiffness_nm_per_rad, dtype=float))
    return TaskSource(theta, k, PathTorques(model, theta, REFERENCE_DT_S), REFERENCE_DT_S, bank)


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e**2))) if e.size else math.nan


def tracking_window(t_s: np.ndarray, task: BenchTask) -> np.ndarray:
    return t_s >= LEAD_IN_S + (SETTLE_S if task.kind == "sine" else 0.0)


def tracking_metrics(log: Log, model: BenchModel, task: BenchTask | None) -> dict[str, Any]:
    """RMS angle error after the lead-in (and a sine's settling), against the reference channel
    where every joint has one, else against the estimate."""
    if task is None or log.t_s.size == 0:
        return {}
    by_reference = all(log.has_reference)
    actual = log.reference_rad if by_reference else log.estimate_rad
    window = tracking_window(log.t_s, task)
    err = (actual - log.theta_des_rad)[window]
    return {
        "tracked_against": "reference channel" if by_reference else "estimate (no reference channel on every joint)",
        "rms_angle_error_rad": rms(err),
        "rms_angle_error_rad_per_joint": {n: rms(err[:, i]) for i, n in enumerate(model.names)},
        "rms_estimate_error_rad": rms((log.estimate_rad - log.reference_rad)[window]) if by_reference else None,
        "metric_window_s": [float(log.t_s[window][0]) if window.any() else None, float(log.t_s[-1])],
        "lead_in_s": LEAD_IN_S,
    }
