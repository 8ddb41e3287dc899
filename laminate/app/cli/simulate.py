"""``laminate simulate``: simulate a design under a controller and a task.

A one-joint design with a joint task (step, sine) runs the single-joint simulator of thesis
chapters 2-5 (:mod:`kinematics.jobs.joint_job`: the joint's own plant, no gravity). Everything
else (any number of joints, tip tasks, gravity) runs the whole-chain simulator
(:mod:`kinematics.jobs.chain_job`): every joint's pouch pair, pumps, sensors, estimator and
decentralised controller driving the Pinocchio chain. Both read the design's identified values
(:mod:`kinematics.sim.design_plant`).
"""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from kinematics.sim import defaults  # plain constants: costs nothing at start-up
from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, WIDTH_HELP, output_help

if TYPE_CHECKING:  # the command's imports are lazy: start-up time
    from kinematics.sim.chain import ChainRun
    from laminate.design.spec import Design, JointBase
    from laminate.layout.layers.paths import Laminate


class ControllerChoice(str, Enum):
    open_loop = "open-loop"
    angle = "angle"
    hierarchical = "hierarchical"
    preview = "preview"
    model_based = "model-based"


class TaskChoice(str, Enum):
    step = "step"
    sine = "sine"
    circle = "circle"
    points = "points"
    via = "via"


class EstimatorChoice(str, Enum):
    kalman = "kalman"
    bayes = "bayes"


SINGLE_JOINT_CONTROLLERS = {"open-loop", "angle", "hierarchical", "preview"}
CHAIN_CONTROLLERS = {"open-loop", "hierarchical", "model-based"}


class FeedbackChoice(str, Enum):
    true = "true"
    deterministic = "deterministic"
    filter = "filter"


MAX_DURATION_S = 600.0  # keeps an accidental --duration 1e6 from running for hours
# --plant-substeps: 100 steps the links at 10 us, past which the 1 kHz pumps and controllers, not
# the links' step, set the accuracy (docs/model.md §8, the plant step).
MAX_PLANT_SUBSTEPS = 100
DEFAULT_TRAJECTORY_EVERY = 10  # control periods per trajectory.csv row: 10 ms at 1 kHz
PLANT_SUBSTEPS_HELP = (f"plant steps per 1 ms control period, 1 to {MAX_PLANT_SUBSTEPS} (10: the links at 0.1 ms, "
                       "for end-stop impacts and slow, barely damped links; docs/model.md §8)")
TRAJECTORY_EVERY_HELP = (f"a trajectory.csv row every N control periods (default {DEFAULT_TRAJECTORY_EVERY}: 10 ms; "
                         "1: every 1 ms period, the pressures that drive robot/robot.xml in MuJoCo step for step)")
# The command-line flag of each task parameter the library names in its errors
# (kinematics.sim.errors.TaskError.parameter).
FLAGS = {"amplitude_deg": "--amplitude", "step_angle_deg": "--step-angle", "radius_mm": "--radius",
         "points_mm": "--points", "centre_mm": "--centre", "via_deg": "--via", "duration_s": "--duration", "freq_hz": "--freq",
         "stiffness_nm_per_rad": "--stiffness", "task": "--task", "controller": "--controller"}
DEFAULT_VOLTAGES = ",".join(f"{v:g}" for v in defaults.OPEN_LOOP_VOLTAGES_V)
DEFAULT_GRAVITY_DIR = "0,0,-1"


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


def parse_rows(text: str, width: int | None, what: str) -> tuple[tuple[float, ...], ...]:
    """``"a,b,c;d,e,f"`` -> rows of floats (each of ``width`` values when given)."""
    rows = []
    for chunk in (c for c in text.split(";") if c.strip()):
        try:
            row = tuple(float(x) for x in chunk.split(","))
        except ValueError:
            raise ValueError(f"{what}: {chunk.strip()!r} is not a comma-separated list of numbers") from None
        if width is not None and len(row) != width:
            raise ValueError(f"{what}: each entry needs {width} numbers, {chunk.strip()!r} has {len(row)}")
        if not all(math.isfinite(x) for x in row):
            raise ValueError(f"{what}: values must be finite, got {chunk.strip()!r}")
        rows.append(row)
    return tuple(rows)


def parse_direction(text: str) -> tuple[float, float, float]:
    """``"X,Y,Z"`` -> a non-zero direction (any length); ``0,0,-1.0`` is ``0,0,-1``."""
    rows = parse_rows(text, 3, "--gravity-dir")
    if len(rows) != 1 or not any(rows[0]):
        raise ValueError(f"--gravity-dir must be one non-zero vector X,Y,Z, got {text!r}")
    x, y, z = rows[0]
    return (x, y, z)


def task_error_text(err: Exception, alternatives: dict[str, float] | None = None) -> str:
    """A library :class:`kinematics.sim.errors.TaskError` worded with this command's flags, and
    what would pass instead (:mod:`kinematics.jobs.feasible`)."""
    flag = FLAGS.get(getattr(err, "parameter", None) or "")
    text = f"{flag}: {err}" if flag else str(err)
    units = {"radius_mm": "mm", "step_angle_deg": "deg", "amplitude_deg": "deg", "freq_hz": "Hz"}
    found = [f"{FLAGS[name]} {value:g} {units[name]}" for name, value in (alternatives or {}).items()]
    return text + (f"; the largest that passes: {' or '.join(found)}" if found else "")


@app.command()
def simulate(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    controller: ControllerChoice | None = typer.Option(
        None, "--controller",
        help="controller (default: hierarchical for a single joint, model-based for a chain)"),
    task: TaskChoice = typer.Option(TaskChoice.step, "--task", help="joint step or sine, tip circle or points, joint via points"),
    freq: float | None = typer.Option(
        None, "--freq", metavar="HZ",
        help=f"sine or circle frequency, Hz (default {defaults.SINE_FREQ_HZ:g}, circle {defaults.CIRCLE_FREQ_HZ:g})"),
    amplitude: float | None = typer.Option(
        None, "--amplitude", metavar="DEG",
        help=f"sine amplitude, degrees (default: single joint {defaults.JOINT_SINE_AMPLITUDE_DEG:g}, "
             f"chain {defaults.CHAIN_SINE_AMPLITUDE_DEG:g} per joint)"),
    step_angle: float | None = typer.Option(
        None, "--step-angle", metavar="DEG",
        help=f"step target angle, degrees (default: single joint {defaults.JOINT_STEP_ANGLE_DEG:g}, "
             f"chain {defaults.CHAIN_STEP_ANGLE_DEG:g} per joint)"),
    stiffness: float | None = typer.Option(
        None, "--stiffness", metavar="NM_PER_RAD",
        help=f"desired joint stiffness, N m/rad (default {defaults.JOINT_STIFFNESS_NM_PER_RAD:g} for a single joint; "
             "a chain: 60 % of each joint's maximum)"),
    duration: float = typer.Option(defaults.DURATION_S, "--duration", metavar="S",
                                   help="simulated time, s (tip tasks add a 2 s lead-in)"),
    voltage: str | None = typer.Option(None, "--voltage", metavar="V0,V1",
                                          help=f"open-loop pump voltages, V (default {DEFAULT_VOLTAGES})"),
    radius: float | None = typer.Option(None, "--radius", metavar="MM",
                                           help="tip circle radius, mm (default: 8 % of the reach, smaller if infeasible)"),
    points: str = typer.Option("", "--points", metavar="X,Y,Z;...", help="tip path points, mm in the fabrication frame"),
    centre: str | None = typer.Option(None, "--centre", metavar="X,Y,Z",
                                      help="tip circle's centre, mm (default: the tip at the working configuration)"),
    via: str = typer.Option("", "--via", metavar="A,B,..;...", help="joint via points, one angle per joint, degrees"),
    gravity: bool | None = typer.Option(None, "--gravity/--no-gravity", help="chain: gravity on (default) or off"),
    gravity_dir: str | None = typer.Option(
        None, "--gravity-dir", metavar="X,Y,Z",
        help=f"chain: gravity's direction in the fabrication frame, z out of the top face (default {DEFAULT_GRAVITY_DIR})"),
    estimator: EstimatorChoice | None = typer.Option(
        None, "--estimator", help="chain: each joint's estimator, a Kalman filter on (4) or Algorithm 1 (default kalman)"),
    view: bool = typer.Option(False, "--view",
                              help="chain: play the motion in the live viewer instead of writing simulation.html"),
    feedback: FeedbackChoice | None = typer.Option(
        None, "--feedback",
        help="angle the controllers feed back: each joint's estimator (filter), the deterministic estimate (15) "
             "(single joint), or the true angle (default: filter for a chain; a single joint: (15) for 'angle', "
             "the true angle otherwise)"),
    seed: int = typer.Option(0, "--seed", help="noise seed"),
    plant_substeps: int = typer.Option(1, "--plant-substeps", metavar="N", help=PLANT_SUBSTEPS_HELP),
    trajectory_every: int = typer.Option(DEFAULT_TRAJECTORY_EVERY, "--trajectory-every", metavar="N",
                                         help=TRAJECTORY_EVERY_HELP),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON on stdout"),
    output: Path | None = typer.Option(None, "-o", "--output", metavar="DIR",
                                          help=output_help("simulation", "out/<design>_simulation")),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
    width: int | None = typer.Option(None, "--width", metavar="N", min=40, help=WIDTH_HELP),
) -> None:
    """Simulate a design: pump-channels, pouches, sensors, estimators and controllers at 1 kHz.

    The metrics go to stdout (the JSON with --json), warnings and errors to stderr."""
    from laminate.app.cli.common import design_errors, fail
    from laminate.design.spec import load_design

    with design_errors():
        design = load_design(design_file)
    try:
        volts = parse_voltages(voltage if voltage is not None else DEFAULT_VOLTAGES)
        direction = parse_direction(gravity_dir) if gravity_dir is not None else None
    except ValueError as err:
        raise fail(str(err)) from None
    _check_numbers(duration, freq, stiffness, amplitude, step_angle, radius)
    _check_steps(plant_substeps, trajectory_every)
    joints = design.joints
    single = (len(joints) == 1 and task in (TaskChoice.step, TaskChoice.sine)
              and (controller is None or controller.value in SINGLE_JOINT_CONTROLLERS))
    name = controller.value if controller is not None else ("hierarchical" if single else "model-based")
    given_for = {"--amplitude": amplitude is not None, "--step-angle": step_angle is not None, "--radius": radius is not None,
                 "--centre": centre is not None, "--points": bool(points), "--via": bool(via), "--freq": freq is not None,
                 "--voltage": voltage is not None}
    _check_task_options(task, name, {flag for flag, given in given_for.items() if given})
    # beside the build folder, not in it: a rebuild replaces out/<design>/
    target = output if output is not None else Path("out") / f"{design.name}_simulation"
    if single:
        given = [flag for flag, value in (("--view", view), ("--points", points), ("--via", via),
                                          ("--gravity/--no-gravity", gravity is not None),
                                          ("--gravity-dir", direction is not None), ("--estimator", estimator is not None))
                 if value]
        if given:
            raise fail(f"{', '.join(given)}: only for chain simulations; the single-joint model of thesis ch. 2-5 "
                       "(this design with --task step or sine) has no tip path, live view, gravity or estimator choice")
        payload = _single_joint(design, joints[0], name, task, freq, amplitude, step_angle, stiffness, duration, volts,
                                feedback, seed, target, force, steps=(plant_substeps, trajectory_every))
    else:
        payload = _chain(design, design_file, name, task, freq, amplitude, step_angle, stiffness, duration, volts,
                         target, force, radius=radius, centre=centre, points=points, via=via, gravity=gravity is not False,
                         direction=direction, estimator=estimator, view=view, feedback=feedback, seed=seed,
                         steps=(plant_substeps, trajectory_every))
    if as_json:
        typer.echo(json.dumps(payload, indent=2))
        return
    _print_summary(design.name, payload, target, width)


# Which tasks each task option is for.
TASK_OPTIONS = {"--amplitude": {"sine"}, "--step-angle": {"step"}, "--radius": {"circle"}, "--centre": {"circle"},
                "--points": {"points"}, "--via": {"via"}, "--freq": {"sine", "circle"}}


def _check_task_options(task: TaskChoice, controller: str, given: set[str]) -> None:
    """Refuse an option given for a task it does not belong to, and voltages outside open loop."""
    from laminate.app.cli.common import fail

    not_for_task = [flag for flag, tasks in TASK_OPTIONS.items() if flag in given and task.value not in tasks]
    if not_for_task:
        raise fail(f"{', '.join(not_for_task)}: not for --task {task.value}")
    if "--voltage" in given and controller != "open-loop":
        raise fail(f"--voltage: not for --task {task.value} with --controller {controller} (open loop only)")


def _check_numbers(duration: float, freq: float | None, stiffness: float | None, amplitude: float | None,
                   step_angle: float | None, radius: float | None) -> None:
    from laminate.app.cli.common import fail

    if not (math.isfinite(duration) and 0.0 < duration <= MAX_DURATION_S):
        raise fail(f"--duration must be in (0, {MAX_DURATION_S:g}] s, got {duration:g}")
    if freq is not None and not (math.isfinite(freq) and 0.0 < freq <= 50.0):
        raise fail(f"--freq must be in (0, 50] Hz, got {freq:g}")
    if stiffness is not None and not (math.isfinite(stiffness) and stiffness > 0.0):
        raise fail(f"--stiffness must be positive, got {stiffness:g}")
    for flag, value in (("--amplitude", amplitude), ("--step-angle", step_angle)):
        if value is not None and not math.isfinite(value):
            raise fail(f"{flag} must be a number of degrees")
    if radius is not None and not (math.isfinite(radius) and radius > 0.0):
        raise fail(f"--radius must be positive, got {radius:g}")


def _check_steps(plant_substeps: int, trajectory_every: int) -> None:
    from laminate.app.cli.common import fail

    if not 1 <= plant_substeps <= MAX_PLANT_SUBSTEPS:
        raise fail(f"--plant-substeps must be a whole number from 1 to {MAX_PLANT_SUBSTEPS}, got {plant_substeps}")
    if trajectory_every < 1:
        raise fail(f"--trajectory-every must be a whole number of control periods, 1 or more, got {trajectory_every}")


def _print_summary(design_name: str, payload: dict, target: Path, width: int | None) -> None:
    """The metrics as a table (pressures in kPa with psi beside), where a tip task was put, and
    each joint's loops, on stdout (``width`` columns: :func:`~laminate.app.cli.common.report_console`);
    the warnings on stderr."""
    from rich.markup import escape
    from rich.table import Table

    from laminate.app.cli.common import console as errors
    from laminate.app.cli.common import report_console

    console = report_console(width)
    table = Table(title=f"{design_name}: {payload['controller']}, {payload['task']}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    metrics = payload["metrics"]
    for key, value in metrics.items():
        if value is None or isinstance(value, dict) or key.startswith("final_pressures"):
            continue
        text = ", ".join(f"{v:.4g}" for v in value) if isinstance(value, list) else f"{value:.4g}"
        table.add_row(key, text)
    kpa, psi = metrics["final_pressures_kpa"], metrics["final_pressures_psi"]
    rows = kpa.items() if isinstance(kpa, dict) else [("", kpa)]
    for joint, values in rows:
        p = psi[joint] if joint else psi
        table.add_row(f"final pressures {joint}".strip(), f"{values[0]:.3g}, {values[1]:.3g} kPa ({p[0]:.3g}, {p[1]:.3g} psi)")
    console.print(table)
    placement = payload.get("placement")
    if placement:
        console.print(f"task placed: {escape(placement['reason'])}", highlight=False)
    for joint, gains in payload.get("gains", {}).get("joints", {}).items():
        loop = gains.get("angle_loop")
        if loop:
            r = loop["report"]
            console.print(f"{joint}: angle loop {loop['target_bandwidth_hz']:.2f} Hz poles, "
                          f"crossover {r['crossover_hz']:.2f} Hz, "
                          f"phase margin {r['phase_margin_deg']:.0f} deg, gain margin {r['gain_margin_db']:.1f} dB",
                          highlight=False)
    for warning in payload.get("warnings", []):
        errors.print(f"[yellow]warning:[/] {escape(warning['message'])}", highlight=False, soft_wrap=True)
    console.print(f"[green]wrote[/] {escape(str(target))}", highlight=False)


def _single_joint(design: Design, joint: JointBase, controller: str, task: TaskChoice, freq: float | None,
                  amplitude: float | None, step_angle: float | None, stiffness: float | None, duration: float,
                  volts: tuple[float, float], feedback: FeedbackChoice | None, seed: int, target: Path,
                  force: bool, steps: tuple[int, int]) -> dict[str, Any]:
    """``steps``: (plant substeps, control periods per trajectory.csv row)."""
    from kinematics.jobs.joint_job import run_joint_job
    from kinematics.sim.design_plant import design_joint_plant
    from kinematics.sim.errors import TaskError
    from kinematics.sim.joint_tasks import JointTask, check_task
    from laminate.app.cli.common import design_errors, fail
    from laminate.app.cli.output import output_folder, write_manifest

    with design_errors():
        plant = design_joint_plant(design)
    fed_back = feedback.value if feedback is not None else None
    if not plant.sensed and controller != "open-loop":
        if feedback is not None:
            raise fail(f"--feedback {feedback.value}: joint {joint.name!r} has no angle sensors (sensor faces: []); its "
                       "controller feeds back nothing (the reference itself: feedforward through the pressure loops)")
        fed_back = "none"
    try:
        spec = JointTask(
            controller=controller,  # type: ignore[arg-type]  # one of SINGLE_JOINT_CONTROLLERS: simulate() chose it
            task=task.value,  # type: ignore[arg-type]  # step or sine here: simulate() chose the single joint for them
            freq_hz=freq if freq is not None else defaults.SINE_FREQ_HZ,
            amplitude_rad=math.radians(amplitude if amplitude is not None else defaults.JOINT_SINE_AMPLITUDE_DEG),
            step_angle_rad=math.radians(step_angle if step_angle is not None else defaults.JOINT_STEP_ANGLE_DEG),
            stiffness_nm_per_rad=stiffness if stiffness is not None else defaults.JOINT_STIFFNESS_NM_PER_RAD,
            duration_s=duration,
            voltages_v=volts,
            feedback=fed_back,  # type: ignore[arg-type]  # a FeedbackChoice value or "none"
            seed=seed,
            plant_substeps=steps[0],
        )
    except ValueError as err:
        raise fail(task_error_text(err)) from None
    try:
        check_task(plant, spec)
    except TaskError as err:
        from kinematics.jobs.feasible import joint_alternatives

        raise fail(task_error_text(err, joint_alternatives(plant, spec, err.parameter))) from None
    with output_folder(target, "simulation", force) as tmp:
        payload = run_joint_job(design, joint, plant, spec, tmp, row_period_s=steps[1] * spec.dt_s)
        write_manifest(tmp, "simulation", design, f"laminate simulate <{design.name}.yaml>")
    return payload


def _chain(design: Design, design_file: Path, controller: str, task: TaskChoice, freq: float | None,
           amplitude: float | None, step_angle: float | None, stiffness: float | None, duration: float,
           volts: tuple[float, float], target: Path, force: bool, *, radius: float | None, centre: str | None,
           points: str, via: str,
           gravity: bool, direction: tuple[float, float, float] | None, estimator: EstimatorChoice | None, view: bool,
           feedback: FeedbackChoice | None, seed: int, steps: tuple[int, int]) -> dict[str, Any]:
    from kinematics.jobs.chain_job import ChainJob, run_chain_job
    from kinematics.plant.chain_dynamics import DEFAULT_GRAVITY_DIRECTION
    from kinematics.sim.errors import TaskError
    from laminate.app.cli.common import design_errors, fail
    from laminate.app.cli.output import output_folder, write_manifest
    from laminate.whatif.laid_out import laid_out

    if feedback is not None and feedback.value == "deterministic":
        raise fail("--feedback deterministic is single-joint only; a chain's controllers see each joint's estimator "
                   "(--feedback filter, the default) or the true angle (--feedback true)")
    if controller not in CHAIN_CONTROLLERS:
        raise fail(f"--controller {controller} runs on single-joint designs only; for {design.name!r} "
                   f"({len(design.joints)} joint(s), task {task.value}) use one of: {', '.join(sorted(CHAIN_CONTROLLERS))}")
    try:
        job = ChainJob(
            task=task.value,
            controller=controller,
            estimator=estimator.value if estimator is not None else "kalman",
            duration_s=duration,
            freq_hz=freq,
            amplitude_deg=amplitude if amplitude is not None else defaults.CHAIN_SINE_AMPLITUDE_DEG,
            step_angle_deg=step_angle if step_angle is not None else defaults.CHAIN_STEP_ANGLE_DEG,
            stiffness_nm_per_rad=stiffness,
            radius_mm=radius,
            centre_mm=_centre(centre),
            points_mm=parse_rows(points, 3, "--points"),  # type: ignore[arg-type]
            via_deg=parse_rows(via, len(design.joints), "--via"),
            gravity=gravity,
            gravity_direction=direction if direction is not None else DEFAULT_GRAVITY_DIRECTION,
            feedback=feedback.value if feedback is not None else "filter",
            voltages_v=volts,
            seed=seed,
            plant_substeps=steps[0],
            trajectory_every=steps[1],
        )
    except ValueError as err:
        raise fail(str(err)) from None
    with design_errors():
        laminate = laid_out(design)
    try:
        with output_folder(target, "simulation", force) as tmp:
            payload, run = run_chain_job(laminate, job, tmp, write_html=not view)
            write_manifest(tmp, "simulation", design, f"laminate simulate <{design.name}.yaml>")
    except TaskError as err:
        from kinematics.jobs.feasible import chain_alternatives

        raise fail(f"{design_file}: {task_error_text(err, chain_alternatives(laminate, job, err.parameter))}") from None
    if view:
        _play_live(laminate, run)
    return payload


def _centre(text: str | None) -> tuple[float, float, float] | None:
    """``--centre X,Y,Z`` -> mm; ValueError unless one point."""
    if text is None:
        return None
    rows = parse_rows(text, 3, "--centre")
    if len(rows) != 1:
        raise ValueError(f"--centre wants one point X,Y,Z (mm), got {text!r}")
    x, y, z = rows[0]
    return (x, y, z)


def _play_live(laminate: Laminate, run: ChainRun) -> None:
    """Loop the run in the live viewer (127.0.0.1) until Ctrl-C. The URL goes to stderr even
    with --json, which keeps stdout for the JSON."""
    import time

    from kinematics.jobs.chain_job import animation_frames
    from kinematics.view.viewer import FPS, LiveViewer
    from laminate.app.cli.common import console

    frames = animation_frames(run)
    with LiveViewer(laminate) as viewer:
        console.print(f"viewer: {viewer.url} (playing the simulated motion; Ctrl-C to stop)", highlight=False)
        if run.trajectory.tip_m is not None:
            viewer.draw_path(run.trajectory.tip_m)
        try:
            while True:
                for q in frames:
                    viewer.show(q)
                    time.sleep(1.0 / FPS)
        except KeyboardInterrupt:
            console.print("stopped")
