"""A bench run's warnings, as ``laminate simulate``'s (:mod:`kinematics.sim.weak_results`): each
joint whose task is faster than its angle loop's poles at the board's sampling rate, and a run
that misses its task by more than a tenth of its amplitude, with the likely cause."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinematics.bench.control import make_bank
from kinematics.bench.log import Log
from kinematics.bench.model import BenchModel
from kinematics.bench.tasks import BenchTask, tracking_window
from kinematics.sim.weak_results import Warning, angle_bandwidths_hz, saturated_share, slowest_channel_s, task_warnings


def bench_warnings(model: BenchModel, task: BenchTask | None, log: Log, tracking: dict[str, Any]) -> list[Warning]:
    """The warnings of a bench task (none for a voltage program, which tracks nothing)."""
    if task is None or not log.t_s.size or tracking.get("rms_angle_error_rad") is None:
        return []
    n = len(model.names)
    gains = make_bank(model, "model-based", task.estimator, np.asarray(task.stiffness_nm_per_rad, dtype=float)).gains_report()
    task_hz = np.full(n, task.freq_hz if task.kind == "sine" else 0.0)
    window = tracking_window(log.t_s, task)
    error = float(tracking["rms_angle_error_rad"])
    return task_warnings(model.names, task_hz, angle_bandwidths_hz(gains), error, abs(task.amplitude_rad), "rad",
                         saturated_share(log.volts[window]), tracking.get("rms_estimate_error_rad"), error, [],
                         slowest_channel_s(model.pumps))
