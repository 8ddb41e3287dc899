"""``laminate build``: validate a design and write its cut files and everything else."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn

from laminate.cli import app
from laminate.cli.common import atomic_output_dir, console, design_errors
from laminate.geometry import build_laminate
from laminate.pipeline import build_steps
from laminate.spec import load_design


@app.command()
def build(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    output: Path | None = typer.Option(None, "-o", "--output", help="output folder (default out/<design name>)"),
) -> None:
    """Build a design: DXF cut files, laser settings, previews, fabrication sheet, manifest."""
    from export.manifest import write_manifest

    with design_errors():
        design = load_design(design_file)
        laminate = build_laminate(design)
    target = output if output is not None else Path("out") / design.name
    steps = build_steps()
    with atomic_output_dir(target) as tmp, Progress(
        SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), console=console, transient=True
    ) as progress:
        task = progress.add_task("building", total=len(steps) + 1)
        for label, step in steps:
            progress.update(task, description=label)
            step(laminate, tmp)
            progress.advance(task)
        progress.update(task, description="manifest")
        write_manifest(laminate, tmp)
        progress.advance(task)
    console.print(f"built [bold]{design.name}[/] into {target}")
