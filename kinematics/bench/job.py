"""One ``laminate run``: connect, measure the link, run a program or a task, write the outputs.

Writes ``log.csv`` (:mod:`kinematics.bench.log`), ``metrics.json`` (the loop's measured rate and
latency, the link's round trip, tracking errors (:mod:`kinematics.bench.tasks`), the bank's
gains, and for a task what the simulator predicts for the same task, without and with the link's
delay: :mod:`kinematics.bench.predict`) and the plots ``laminate simulate`` writes for the design
(one joint: ``tracking.png``, ``estimate.png``, ``pump.png``; a chain: ``joints.png``,
``pressures.png``, ``tip.png``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from kinematics.bench.link import BoardLink
from kinematics.bench.log import log_of, log_text
from kinematics.bench.model import BenchModel
from kinematics.bench.program import Program
from kinematics.bench.realtime import leave_realtime
from kinematics.bench.runner import Limits, Outcome, TaskSource, run_loop
from kinematics.bench.tasks import LEAD_IN_S, BenchTask, make_source, tracking_metrics
from kinematics.bench.timing import timing_metrics
from kinematics.bench.weak import bench_warnings
from laminate.joint_physics.units import PA_PER_PSI


def limits_of(model: BenchModel) -> Limits:
    hw, design = model.hardware, model.design
    rated = [(j.rated_pressure_kpa or design.rated_pressure_kpa) * 1e3 / PA_PER_PSI
             for name in model.names for j in design.joints if j.name == name]
    return Limits(np.array([j.theta_min_rad for j in model.joints]), np.array([j.theta_max_rad for j in model.joints]),
                  math.radians(hw.limit_margin_deg), np.array(rated), hw.supply_v)


def run_bench(model: BenchModel, link: BoardLink, program: Program | None, task: BenchTask | None,
              duration_s: float | None, out_dir: Path) -> tuple[dict[str, Any], Outcome]:
    """Run on an open ``link`` and write the outputs into ``out_dir``; returns (metrics, outcome)."""
    from kinematics.bench.plots import write_plots

    round_trip = link.round_trip_s()
    source = make_source(model, program, task, duration_s, task.estimator if task is not None else "kalman")
    hw = model.hardware
    n = len(model.names)
    source(0.0, np.full((n, 2), 0.5), np.zeros((n, 2)))  # compiles the bank's kernels before the first frame
    source.bank.reset()  # type: ignore[attr-defined]
    outcome = run_loop(link, model.names, model.conditioning, list(model.estimators), source, limits_of(model),
                       hw.sampling_interval_ms * 1e-3, hw.link_timeout_ms * 1e-3)
    leave_realtime()
    log = log_of(model.names, outcome.record)
    (out_dir / "log.csv").write_text(log_text(log), encoding="utf-8")
    payload: dict[str, Any] = {
        "design": model.design.name,
        "mode": "program" if program is not None else f"task {task.kind}" if task else "",
        "task": ({"kind": task.kind, "controller": task.controller, "estimator": task.estimator,
                  "amplitude_rad": task.amplitude_rad, "freq_hz": task.freq_hz,
                  "stiffness_nm_per_rad": list(task.stiffness_nm_per_rad)} if task is not None else None),
        "firmware": f"{link.firmware} {'.'.join(map(str, link.firmware_version or ()))}".strip(),
        "stopped": outcome.stop_reason,
        "pumps_zeroed": outcome.pumps_zeroed,
        "timing": timing_metrics(outcome.record, round_trip, hw),
        "tracking": tracking_metrics(log, model, task),
        "controller_gains": source.bank.gains_report(),  # type: ignore[attr-defined]
    }
    if isinstance(source, TaskSource) and task is not None and log.t_s.size:
        from kinematics.bench.predict import link_delay_periods, predict

        payload["simulated"] = predict(model, task, source.duration_s - LEAD_IN_S, link_delay_periods(payload["timing"]))
    payload["warnings"] = bench_warnings(model, task, log, payload["tracking"])
    payload["outputs"] = ["log.csv", *write_plots(model, log, outcome.record, out_dir), "metrics.json"]
    (out_dir / "metrics.json").write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return payload, outcome
