"""``laminate run``: the design on its bench, an Arduino running StandardFirmata (or
``laminate emulate``): a voltage program or a task under the simulator's estimator and
controllers, every pump to 0 V on every way out (:mod:`kinematics.bench`)."""

from __future__ import annotations

import json
import math
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, output_help

if TYPE_CHECKING:  # the command's imports are lazy: start-up time
    from rich.console import Console

    from kinematics.bench.link import BoardLink
    from kinematics.bench.model import BenchModel
    from kinematics.bench.tasks import BenchTask

MAX_DURATION_S = 3600.0


class BenchTaskChoice(str, Enum):
    step = "step"
    sine = "sine"


class BenchControllerChoice(str, Enum):
    model_based = "model-based"
    hierarchical = "hierarchical"


class BenchEstimatorChoice(str, Enum):
    kalman = "kalman"
    bayes = "bayes"


@app.command()
def run(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file with a hardware: section"),
    port: str | None = typer.Option(None, "--port", metavar="PORT", help="serial port of the board (default: hardware.port)"),
    task: BenchTaskChoice | None = typer.Option(None, "--task", help="track a joint step or sine"),
    program: Path | None = typer.Option(None, "--program", metavar="FILE.csv",
                                        help="play a voltage program (laminate experiment)"),
    duration: float | None = typer.Option(None, "--duration", metavar="S",
                                             help="run time, s (task: default as laminate simulate's, after a 3 s lead-in; "
                                                  "program: its length)"),
    controller: BenchControllerChoice = typer.Option(BenchControllerChoice.model_based, "--controller",
                                                     help="task: the controller bank's model-based controller or thesis "
                                                          "chapter 5's hierarchical one"),
    estimator: BenchEstimatorChoice = typer.Option(BenchEstimatorChoice.kalman, "--estimator",
                                                   help="each joint's estimator: a Kalman filter on (4) or Algorithm 1"),
    freq: float = typer.Option(1.0, "--freq", metavar="HZ", help="sine frequency, Hz"),
    amplitude: float | None = typer.Option(None, "--amplitude", metavar="DEG",
                                           help="sine amplitude or step angle, degrees (defaults as laminate simulate's)"),
    stiffness: float | None = typer.Option(None, "--stiffness", metavar="NM_PER_RAD",
                                           help="desired stiffness, N m/rad (defaults as laminate simulate's)"),
    reset_wait: float | None = typer.Option(None, "--reset-wait", metavar="S",
                                            help="wait for the board's auto-reset, s (default: hardware.reset_wait_s)"),
    realtime: bool = typer.Option(False, "--realtime",
                                  help="run the loop at real-time priority (SCHED_RR; needs root or CAP_SYS_NICE)"),
    as_json: bool = typer.Option(False, "--json", help="print metrics.json on stdout"),
    output: Path | None = typer.Option(None, "-o", "--output", metavar="DIR", help=output_help("bench run", "out/<design>_run")),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
) -> None:
    """Run the design on its bench: log every frame, measure the loop, stop safely."""
    from laminate.app.cli.common import console, design_errors, fail, report_console
    from laminate.app.cli.output import output_folder, write_manifest
    from laminate.design.spec import load_design

    if (task is None) == (program is None):
        raise fail("give exactly one of --task (step, sine) or --program FILE.csv")
    if duration is not None and not (math.isfinite(duration) and 0 < duration <= MAX_DURATION_S):
        raise fail(f"--duration must be in (0, {MAX_DURATION_S:g}] s, got {duration:g}")
    if not (math.isfinite(freq) and 0 < freq <= 20):
        raise fail(f"--freq must be in (0, 20] Hz, got {freq:g}")
    if reset_wait is not None and not (math.isfinite(reset_wait) and 0 <= reset_wait <= 60):
        raise fail(f"--reset-wait must be in [0, 60] s, got {reset_wait:g}")
    with design_errors():
        design = load_design(design_file)
        from kinematics.bench.model import bench_model
        from kinematics.bench.program import read_program

        model = bench_model(design)
        plan = read_program(program, model.names, model.hardware.supply_v) if program is not None else None
    hw = model.hardware
    device = port or hw.port
    if not device:
        raise fail(f"{design_file}: no serial port: give --port or hardware.port")
    bench_task = _task(model, task, controller, estimator, freq, amplitude, stiffness) if task is not None else None
    target = output if output is not None else Path("out") / f"{design.name}_run"
    with output_folder(target, "bench", force) as tmp:
        link = _connect(device, model, reset_wait if reset_wait is not None else hw.reset_wait_s)
        if realtime:  # after the library's busy wait for the reset, for the loop and its reader thread
            from kinematics.bench.realtime import request_realtime

            warning = request_realtime((0, *link.reader_thread_ids()))
            if warning:
                console.print(f"[yellow]warning:[/] {warning}", highlight=False)
        try:
            from kinematics.bench.job import run_bench

            run_s = duration if task is None else (duration or _default_duration())
            payload, outcome = run_bench(model, link, plan, bench_task, run_s, tmp)
        finally:
            link.close()
        write_manifest(tmp, "bench", design, f"laminate run <{design.name}.yaml>")
    if as_json:
        typer.echo(json.dumps(payload, indent=2, sort_keys=True))
    _report(report_console(stderr=as_json), payload, target)  # stdout, unless the JSON has it
    if outcome.stop_reason is not None:
        zeroed = ("every pump was sent 0 V" if outcome.pumps_zeroed else
                  "the 0 V could not be sent: the board holds its last PWM; switch off the pump supply")
        console.print(f"[bold red]stopped:[/] {outcome.stop_reason}; {zeroed}", highlight=False, soft_wrap=True)
        raise typer.Exit(1)


def _task(model: BenchModel, task: BenchTaskChoice, controller: BenchControllerChoice, estimator: BenchEstimatorChoice,
          freq: float, amplitude: float | None, stiffness: float | None) -> BenchTask:
    from kinematics.bench.control import p_max_psi
    from kinematics.bench.tasks import BenchTask, default_stiffness
    from kinematics.sim import defaults
    from laminate.app.cli.common import fail

    if model.single:
        default_rad = math.radians(defaults.JOINT_SINE_AMPLITUDE_DEG if task.value == "sine" else defaults.JOINT_STEP_ANGLE_DEG)
        k = [stiffness if stiffness is not None else defaults.JOINT_STIFFNESS_NM_PER_RAD]
    else:
        default_rad = math.radians(defaults.CHAIN_SINE_AMPLITUDE_DEG if task.value == "sine" else defaults.CHAIN_STEP_ANGLE_DEG)
        k = [stiffness] * len(model.names) if stiffness is not None else list(default_stiffness(model, p_max_psi(model)))
    blind = [j.name for j in model.design.joints if j.name in model.names and not model.design.sensor_of(j).faces]
    if blind:
        raise fail(f"--task: joint(s) {', '.join(map(repr, blind))} carry no angle sensors (sensor faces: []): a task feeds "
                   "back each joint's sensed angle, which they cannot give (a reference channel is read for calibration and "
                   "the safety stop, not fed back); drive them open loop with --program FILE.csv (laminate experiment)")
    angle = math.radians(amplitude) if amplitude is not None else default_rad
    if stiffness is not None and not (math.isfinite(stiffness) and stiffness > 0):
        raise fail(f"--stiffness must be positive, got {stiffness:g}")
    for name, j in zip(model.names, model.joints, strict=True):
        lo, hi = (-abs(angle), abs(angle)) if task.value == "sine" else (angle, angle)
        if not (j.theta_min_rad < lo and hi < j.theta_max_rad):
            raise fail(f"--amplitude: joint {name!r} would go to [{math.degrees(lo):.1f}, {math.degrees(hi):.1f}] deg, outside "
                       f"its limits ({math.degrees(j.theta_min_rad):.1f}, {math.degrees(j.theta_max_rad):.1f}) deg")
    return BenchTask(task.value, controller.value, estimator.value, angle, freq, tuple(float(x) for x in k))


def _default_duration() -> float:
    from kinematics.sim import defaults

    return defaults.DURATION_S


def _connect(device: str, model: BenchModel, reset_wait_s: float) -> BoardLink:
    import serial

    from kinematics.bench.link import BoardLink
    from laminate.app.cli.common import fail

    pins = [p for j in model.conditioning.joints for p in j.pumps]
    try:
        return BoardLink(device, model.hardware, pins, reset_wait_s)
    except (serial.SerialException, OSError) as err:
        raise fail(f"cannot open the board on {device}: {err}") from None


def _report(console: Console, payload: dict, target: Path) -> None:
    from rich.markup import escape

    from laminate.app.cli.common import console as errors

    timing = payload["timing"]
    rate = timing["loop_rate_hz"]
    lat = timing["host_latency_ms"]["median"]
    rt = timing["round_trip_ms"]["median"]
    parts = [f"{timing['frames']} frames", f"loop {rate:.1f} Hz" if rate else "no loop rate",
             f"host latency {lat:.2f} ms" if lat is not None else "", f"round trip {rt:.1f} ms" if rt is not None else ""]
    tracking = payload.get("tracking") or {}
    if tracking.get("rms_angle_error_rad") is not None:
        parts.append(f"RMS error {math.degrees(tracking['rms_angle_error_rad']):.2f} deg")
    console.print(", ".join(p for p in parts if p), highlight=False)
    for warning in payload.get("warnings", []):
        errors.print(f"[yellow]warning:[/] {escape(warning['message'])}", highlight=False, soft_wrap=True)
    console.print(f"[green]wrote[/] {escape(str(target))}", highlight=False)
