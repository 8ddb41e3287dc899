"""``laminate experiment``: write the voltage program of an identification experiment
(:mod:`kinematics.bench.experiment`) for ``laminate run --program``."""

from __future__ import annotations

import math
import os
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from laminate.app.cli.app import app

if TYPE_CHECKING:  # the command's imports are lazy: start-up time
    from kinematics.bench.experiment import Scales
    from kinematics.bench.model import BenchModel


class ExperimentKind(str, Enum):
    probe = "probe"
    identify = "identify"


@app.command()
def experiment(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file with a hardware: section"),
    kind: ExperimentKind = typer.Option(..., "--kind", help="probe: the identification program small and slow, run first; "
                                                           "identify: sweeps, steps and chirps for laminate identify"),
    probe: Path | None = typer.Option(None, "--probe", metavar="LOG.csv",
                                      help="identify: scale the program to what the probe's run logged "
                                           "(laminate run --program probe.csv)"),
    output: Path = typer.Option(..., "-o", "--output", metavar="PROGRAM.csv",
                                help="program file to write (replaces only a program laminate wrote)"),
    duration: float | None = typer.Option(None, "--duration", metavar="S",
                                          help="length, s (default 60; every part scales alike)"),
) -> None:
    """Write a voltage program per pump (t_s, <joint>_v_top_v, <joint>_v_bottom_v, ...)."""
    from rich.markup import escape

    from laminate.app.cli.common import console, design_errors, fail, report_console
    from laminate.design.spec import load_design

    if duration is not None and not (math.isfinite(duration) and 5.0 <= duration <= 3600.0):
        raise fail(f"--duration must be in [5, 3600] s, got {duration:g}")
    with design_errors():
        design = load_design(design_file)
        from kinematics.bench.experiment import DURATION_S, identification_program
        from kinematics.bench.model import bench_model
        from kinematics.bench.program import STAMP, program_text

        model = bench_model(design)
    target = Path(output)
    if target.is_dir():
        raise fail(f"{target} is a folder; -o takes the program file to write")
    if target.exists() or target.is_symlink():
        try:
            ours = target.is_file() and target.read_text(encoding="utf-8").startswith(STAMP)
        except (OSError, UnicodeDecodeError):
            ours = False
        if not ours:
            raise fail(f"{target} exists and is not a program laminate wrote: not replaced; choose another name")
    seconds = duration if duration is not None else DURATION_S
    scales = _scales(model, kind, probe, duration)
    program = identification_program(len(model.names), model.hardware.supply_v, seconds, scales)
    text = program_text(program, model.names, f"--kind {kind.value}, design {design.name}, {seconds:g} s, "
                                               f"sha256 {design.content_hash[:16]}"
                                               + (f", scaled to the probe {probe.name}" if probe is not None else ""))
    tmp = target.with_name(f".{target.name}.laminate-tmp")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, target)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise fail(f"cannot write {target}: {err.strerror or err}") from None
    report = report_console()
    report.print(f"[green]wrote[/] {escape(str(target))} ({program.t_s.size} rows, {seconds:g} s, "
                  f"{len(model.names)} joint(s))", highlight=False)
    if kind is ExperimentKind.identify and probe is None:
        console.print("[yellow]warning:[/] not scaled to the robot: a robot unlike its design can swing past its limits "
                      "(run --kind probe first, then --probe LOG.csv)", highlight=False)
    for name, s in zip(model.names, scales or (), strict=False):
        report.print(f"{name}: sweep ratio {s.sweep_ratio:.2g} up, {s.sweep_ratio_bottom:.2g} down, steps at "
                      f"{s.step_scale:.0%}, chirp +-{s.chirp_amplitude:.0%} of the supply", highlight=False)


def _scales(model: BenchModel, kind: ExperimentKind, probe: Path | None, duration: float | None) -> tuple[Scales, ...] | None:
    """Each joint's program scales: the probe's, the nominal program's, or scaled to a probe's log."""
    from laminate.app.cli.common import design_errors, fail

    if kind is ExperimentKind.probe:
        from kinematics.bench.staging import PROBE_SCALES

        if probe is not None:
            raise fail("--probe: only for --kind identify")
        if duration is not None:
            raise fail("--duration: not for --kind probe (it keeps the program's 60 s pace: its chirp must dwell "
                       "on each frequency as long as the full one will)")
        return (PROBE_SCALES,) * len(model.names)
    if probe is None:
        return None
    from kinematics.bench.log import read_log
    from kinematics.bench.staging import measure_probe, scaled

    with design_errors():
        log = read_log(probe, model.names)
    try:
        return scaled(model, measure_probe(model, log))
    except ValueError as err:
        raise fail(f"{probe}: {err}") from None
