"""``laminate build``: validate a design and write its cut files and everything else."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from laminate.cli.app import app
from laminate.cli.options import FORCE_HELP, output_help

if TYPE_CHECKING:
    from laminate.layout_shortfalls import LayoutError


@app.command()
def build(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    output: Path | None = typer.Option(
        None, "-o", "--output", metavar="DIR", help=output_help("build", "out/<design name>")),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
    allow_drc_errors: bool = typer.Option(
        False, "--allow-drc-errors",
        help="write the files even when design rules fail (violations marked on the preview's DRC layer); "
             "a layout that does not fit writes its preview only, each shortfall marked",
    ),
) -> None:
    """Build a design: DXF cut files, laser settings, previews, fabrication sheet, manifest."""
    from laminate.cli.common import without_cycle_collection

    with without_cycle_collection():  # its imports too
        _build(design_file, output, force, allow_drc_errors)


def _build(design_file: Path, output: Path | None, force: bool, allow_drc_errors: bool) -> None:
    from rich.markup import escape
    from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn

    from laminate.cli.common import console, design_errors, fail
    from laminate.cli.output import output_folder
    from laminate.cli.shortfalls import layout_failures
    from laminate.cli.tables import rules_table
    from laminate.layout_shortfalls import LayoutError
    from laminate.pipeline import BuildContext, build_steps, write_outputs
    from laminate.shortfall import build_explained
    from laminate.spec import load_design

    with design_errors():
        design = load_design(design_file)
        try:
            context = BuildContext(build_explained(design))
        except LayoutError as err:
            if allow_drc_errors:
                _write_failure(err, output if output is not None else Path("out") / design.name, force)
            with layout_failures():
                raise
        failed = [r for r in context.rule_results if r.status == "fail"]
        if failed:
            console.print(rules_table(failed, f"{design.name}: failed design rules", console.width))
            if not allow_drc_errors:
                raise fail(
                    f"{design_file}: {len(failed)} design rule(s) fail ({', '.join(r.rule for r in failed)}); "
                    f"nothing written (use --allow-drc-errors to write the files anyway; "
                    f"`laminate check --verbose {design_file}` gives the full text)"
                )
        target = output if output is not None else Path("out") / design.name
        steps = build_steps()
        with output_folder(target, "build", force) as tmp, Progress(
            SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), console=console, transient=True,
            auto_refresh=False,  # redrawn after each step: no refresh thread needed
        ) as progress:
            task = progress.add_task("building", total=len(steps) + 1)

            def advance(label: str) -> None:
                progress.update(task, description=label)
                progress.advance(task)
                progress.refresh()

            write_outputs(context, tmp, advance)
    console.print(f"built [bold]{escape(design.name)}[/] into {escape(str(target))}", highlight=False)


def _write_failure(error: LayoutError, target: Path, force: bool) -> None:
    """``--allow-drc-errors`` on a layout that does not fit: its picture (``preview.svg``,
    ``preview.png``) and the manifest."""
    from export.failure_preview import write_failure_previews
    from export.manifest import write_failure_manifest
    from laminate.cli.common import console
    from laminate.cli.output import output_folder

    with output_folder(target, "build", force) as tmp:
        write_failure_previews(error, tmp)
        write_failure_manifest(error.regions.design, tmp)
    console.print(f"wrote the layout's shortfalls, marked, into {target}/preview.svg", highlight=False, soft_wrap=True)
