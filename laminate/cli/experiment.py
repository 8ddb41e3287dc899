"""``laminate experiment``: write the voltage program of an identification experiment
(:mod:`kinematics.bench.experiment`) for ``laminate run --program``."""

from __future__ import annotations

import math
import os
from enum import Enum
from pathlib import Path

import typer

from laminate.cli.app import app


class ExperimentKind(str, Enum):
    identify = "identify"


@app.command()
def experiment(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file with a hardware: section"),
    kind: ExperimentKind = typer.Option(..., "--kind", help="identify: sweeps, steps and chirps for laminate identify"),
    output: Path = typer.Option(..., "-o", "--output", metavar="PROGRAM.csv",
                                help="program file to write (replaces only a program laminate wrote)"),
    duration: float | None = typer.Option(None, "--duration", metavar="S",
                                          help="length, s (default 60; every part scales alike)"),
) -> None:
    """Write a voltage program per pump (t_s, <joint>_v_top_v, <joint>_v_bottom_v, ...)."""
    from rich.markup import escape

    from laminate.cli.common import console, design_errors, fail
    from laminate.spec import load_design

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
    program = identification_program(len(model.names), model.hardware.supply_v, seconds)
    text = program_text(program, model.names, f"--kind {kind.value}, design {design.name}, {seconds:g} s, "
                                               f"sha256 {design.content_hash[:16]}")
    tmp = target.with_name(f".{target.name}.laminate-tmp")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, target)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise fail(f"cannot write {target}: {err.strerror or err}") from None
    console.print(f"[green]wrote[/] {escape(str(target))} ({program.t_s.size} rows, {seconds:g} s, "
                  f"{len(model.names)} joint(s))", highlight=False)
