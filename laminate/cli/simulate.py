"""``laminate simulate``: simulate a design's joint under a controller and a task.

One-joint designs run the single-joint simulator (:func:`simulate_single_joint`, which a
multi-joint version can call per joint); designs with more joints are not supported yet.
"""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path
from typing import Any, Optional

import typer
from rich.table import Table

from laminate.cli import app
from laminate.cli.common import atomic_output_dir, console, design_errors, fail
from laminate.spec import load_design


class ControllerChoice(str, Enum):
    open_loop = "open-loop"
    angle = "angle"
    hierarchical = "hierarchical"
    preview = "preview"


class TaskChoice(str, Enum):
    step = "step"
    sine = "sine"


class FeedbackChoice(str, Enum):
    true = "true"
    deterministic = "deterministic"
    filter = "filter"


MAX_DURATION_S = 600.0  # keeps an accidental --duration 1e6 from running for hours


def parse_voltages(text: str) -> tuple[float, float]:
    """``"V0,V1"`` -> two pump voltages in [0, 12] V; ValueError with a message otherwise."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise ValueError(f"--voltage wants two comma-separated volts 'V0,V1', got {text!r}")
    try:
        v = (float(parts[0]), float(parts[1]))
    except ValueError:
        raise ValueError(f"--voltage wants numbers, got {text!r}") from None
    for x in v:
        if not (math.isfinite(x) and 0.0 <= x <= 12.0):
            raise ValueError(f"--voltage values must lie in [0, 12] V (the pump supply), got {text!r}")
    return v


def simulate_single_joint(design: Any, joint: Any, task: Any, out_dir: Path) -> dict[str, Any]:
    """Run ``task`` (a :class:`kinematics.joint_tasks.JointTask`) on one design joint.

    Writes ``tracking.png`` (Fig. 12 style), ``estimate.png`` (Fig. 10 style), ``pump.png`` and
    ``metrics.json`` into ``out_dir``; returns the JSON payload. Raises ValueError for a task the
    joint cannot do.
    """
    from kinematics import joint_plots
    from kinematics.joint_tasks import Plant, plant_params, run_joint_task
    from kinematics.pouch_model import joint_params_from_spec

    plant = Plant(joint=joint_params_from_spec(joint))
    result = run_joint_task(plant, task)
    run = result.run
    label = (f"{task.task} to {math.degrees(task.step_angle_rad):.0f} deg" if task.task == "step"
             else f"{task.freq_hz:g} Hz sine, {math.degrees(task.amplitude_rad):.0f} deg")
    title = f"{design.name}/{joint.name}: {task.controller}, {label}"
    outputs = [
        joint_plots.plot_tracking(run, out_dir / "tracking.png", title, stiffness=True).name,
        joint_plots.plot_estimation(run, out_dir / "estimate.png", title, show_desired=task.controller != "open-loop").name,
        joint_plots.plot_pump(run, out_dir / "pump.png", title).name,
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
        "outputs": outputs + ["metrics.json"],
    }
    (out_dir / "metrics.json").write_text(json.dumps(payload, indent=2) + "\n")
    return payload


@app.command()
def simulate(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    controller: ControllerChoice = typer.Option(ControllerChoice.hierarchical, "--controller", help="controller to run"),
    task: TaskChoice = typer.Option(TaskChoice.step, "--task", help="step to [angle, stiffness] or sine tracking"),
    freq: float = typer.Option(1.0, "--freq", metavar="HZ", help="sine frequency, Hz"),
    amplitude: Optional[float] = typer.Option(
        None, "--amplitude", metavar="DEG", help="sine amplitude (default 30) or step angle (default 60), degrees"),
    stiffness: float = typer.Option(1.0, "--stiffness", metavar="NM_PER_RAD", help="desired joint stiffness, N m/rad"),
    duration: float = typer.Option(6.0, "--duration", metavar="S", help="simulated time, s"),
    voltage: str = typer.Option("5,5", "--voltage", metavar="V0,V1", help="open-loop pump voltages, V"),
    feedback: Optional[FeedbackChoice] = typer.Option(
        None, "--feedback", help="angle fed back (default: estimate (15) for 'angle', ground truth otherwise)"),
    seed: int = typer.Option(0, "--seed", help="noise seed"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON on stdout"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="output folder (default out/<design>/simulation)"),
) -> None:
    """Simulate a joint: pump-channels, pouches, sensors, estimators and a controller at 1 kHz."""
    from kinematics.joint_tasks import DEFAULT_AMPLITUDE_RAD, STEP_TARGET_RAD, JointTask, check_task
    from kinematics.pouch_model import joint_params_from_spec
    from kinematics.joint_tasks import Plant

    with design_errors():
        design = load_design(design_file)
    try:
        volts = parse_voltages(voltage)
    except ValueError as err:
        raise fail(str(err)) from None
    joints = design.joints
    if len(joints) != 1:
        raise fail(f"{design_file}: design {design.name!r} has {len(joints)} joints; "
                   "multi-joint simulation not implemented yet (single-joint designs only)")
    if not (math.isfinite(duration) and 0.0 < duration <= MAX_DURATION_S):
        raise fail(f"--duration must be in (0, {MAX_DURATION_S:g}] s, got {duration:g}")
    if not (math.isfinite(freq) and 0.0 < freq <= 50.0):
        raise fail(f"--freq must be in (0, 50] Hz, got {freq:g}")
    if not (math.isfinite(stiffness) and stiffness > 0.0):
        raise fail(f"--stiffness must be positive, got {stiffness:g}")
    if amplitude is not None and not math.isfinite(amplitude):
        raise fail("--amplitude must be a number of degrees")
    angle_rad = math.radians(amplitude) if amplitude is not None else None
    try:
        spec = JointTask(
            controller=controller.value,  # type: ignore[arg-type]
            task=task.value,  # type: ignore[arg-type]
            freq_hz=freq,
            amplitude_rad=angle_rad if (angle_rad is not None and task == TaskChoice.sine) else DEFAULT_AMPLITUDE_RAD,
            step_angle_rad=angle_rad if (angle_rad is not None and task == TaskChoice.step) else STEP_TARGET_RAD,
            stiffness_nm_per_rad=stiffness,
            duration_s=duration,
            voltages_v=volts,
            feedback=feedback.value if feedback is not None else None,  # type: ignore[arg-type]
            seed=seed,
        )
        check_task(Plant(joint=joint_params_from_spec(joints[0])), spec)
    except ValueError as err:
        raise fail(str(err)) from None
    target = out if out is not None else Path("out") / design.name / "simulation"
    with atomic_output_dir(target) as tmp:
        payload = simulate_single_joint(design, joints[0], spec, tmp)
    if as_json:
        typer.echo(json.dumps(payload, indent=2))
        return
    table = Table(title=f"{design.name}/{joints[0].name}: {spec.controller}, {spec.task}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, value in payload["metrics"].items():
        if value is None:
            continue
        text = ", ".join(f"{v:.4g}" for v in value) if isinstance(value, list) else f"{value:.4g}"
        table.add_row(key, text)
    console.print(table)
    console.print(f"[green]wrote[/] {target}")
