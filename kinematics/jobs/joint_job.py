"""One ``laminate simulate`` run of a one-joint design with a joint task (step or sine): the
single-joint model of thesis chapters 2-5 -> plots and metrics.

The command line parses options into a :class:`kinematics.sim.joint_tasks.JointTask`;
:func:`run_joint_job` runs it and writes ``tracking.png`` (Fig. 12 style), ``estimate.png``
(Fig. 10 style), ``pump.png``, ``trajectory.csv`` and ``metrics.json``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from kinematics.jobs.trajectory_csv import ROW_PERIOD_S, TRAJECTORY_CSV, joint_columns, write_trajectory_csv
from kinematics.sim.joint_tasks import JointTask, Plant, plant_params, run_joint_task
from kinematics.sim.weak_results import joint_warnings
from kinematics.view import joint_plots
from laminate.design.spec import Design, JointBase


def run_joint_job(design: Design, joint: JointBase, plant: Plant, task: JointTask, out_dir: Path,
                  row_period_s: float = ROW_PERIOD_S) -> dict[str, Any]:
    """Run ``task`` (a :class:`kinematics.sim.joint_tasks.JointTask`) on ``plant`` (a
    :class:`kinematics.sim.joint_tasks.Plant`), the design's one joint; ``trajectory.csv`` has a
    row every ``row_period_s``.

    Writes ``tracking.png`` (Fig. 12 style), ``estimate.png`` (Fig. 10 style), ``pump.png`` and
    ``metrics.json`` into ``out_dir``; returns the JSON payload. Raises ValueError for a task the
    joint cannot do.
    """
    result = run_joint_task(plant, task)
    run = result.run
    label = (f"{task.task} to {math.degrees(task.step_angle_rad):.0f} deg" if task.task == "step"
             else f"{task.freq_hz:g} Hz sine, {math.degrees(task.amplitude_rad):.0f} deg")
    title = f"{design.name}/{joint.name}: {task.controller}, {label}"
    outputs = [
        joint_plots.plot_tracking(run, out_dir / "tracking.png", title, stiffness=True).name,
        joint_plots.plot_estimation(run, out_dir / "estimate.png", title, show_desired=task.controller != "open-loop").name,
        joint_plots.plot_pump(run, out_dir / "pump.png", title).name,
        write_trajectory_csv(out_dir / TRAJECTORY_CSV, run.t_s, joint_columns(
            joint.name, run.theta_rad, run.theta_des_rad, run.theta_filter_rad, run.pressure_psi, run.voltage_v),
            row_period_s).name,
    ]
    payload: dict[str, Any] = {
        "design": design.name,
        "joint": joint.name,
        "task": task.task,
        "controller": task.controller,
        "feedback": task.feedback_used,
        "reference": {
            "step_angle_rad": task.step_angle_rad if task.task == "step" else None,
            "freq_hz": task.freq_hz if task.task == "sine" else None,
            "amplitude_rad": task.amplitude_rad if task.task == "sine" else None,
            "stiffness_nm_per_rad": task.stiffness_nm_per_rad,
            "duration_s": task.duration_s,
            "voltages_v": list(task.voltages_v) if task.controller == "open-loop" else None,
        },
        "metrics": result.metrics,
        "params": plant_params(plant, task),
        "controller_gains": result.controller_gains,
        "control_rate_hz": 1.0 / task.dt_s,
        "seed": task.seed,
        "trajectory_csv": {"file": TRAJECTORY_CSV, "row_period_s": row_period_s,
                           "q_est": "the Bayes filter (Algorithm 1); the angle fed back is the 'feedback' field's"},
        "outputs": outputs + ["metrics.json"],
        "warnings": joint_warnings(plant, task, result),
    }
    (out_dir / "metrics.json").write_text(json.dumps(payload, indent=2) + "\n")
    return payload
