"""``laminate build``: validate a design and write its cut files and everything else."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, WIDTH_HELP, output_help

if TYPE_CHECKING:
    from laminate.layout.lanes.shortfalls import LayoutError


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
    width: int | None = typer.Option(None, "--width", metavar="N", min=40, help=WIDTH_HELP),
) -> None:
    """Build a design: DXF cut files, laser settings, previews, fabrication sheet, manifest."""
    from laminate.app.cli.common import without_cycle_collection

    with without_cycle_collection():  # its imports too
        _build(design_file, output, force, allow_drc_errors, width)


def _build(design_file: Path, output: Path | None, force: bool, allow_drc_errors: bool, width: int | None) -> None:
    from concurrent.futures import ThreadPoolExecutor

    from rich.markup import escape
    from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn

    from laminate.app.cli.common import console, design_errors, fail, report_console
    from laminate.app.cli.output import output_folder
    from laminate.app.cli.shortfalls import layout_failures
    from laminate.app.cli.tables import rules_table
    from laminate.app.pipeline import BuildContext, build_steps, write_outputs
    from laminate.design.spec import load_design
    from laminate.layout.lanes.shortfalls import LayoutError
    from laminate.rules import run_rules
    from laminate.whatif.laid_out import laid_out

    with design_errors():
        design = load_design(design_file)
        target = output if output is not None else Path("out") / design.name
        try:
            laminate = laid_out(design)
        except LayoutError as err:
            if allow_drc_errors:
                _write_failure(err, target, force)
            with layout_failures():
                raise
    steps = build_steps()
    # the design rules run beside the files (shapely releases the GIL); a build they fail is
    # never committed: its staging folder is dropped, and the previous output, if any, stays
    with ThreadPoolExecutor(max_workers=1) as pool, design_errors():
        context = BuildContext(laminate, pool.submit(run_rules, laminate))
        with output_folder(target, "build", force) as tmp, Progress(
            SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), console=console, transient=True,
            auto_refresh=False,  # redrawn after each step: no refresh thread needed
            disable=not console.is_terminal,  # no spinner (nor its blank line) in a log
        ) as progress:
            task = progress.add_task("building", total=len(steps) + 1)

            def advance(label: str) -> None:
                progress.update(task, description=label)
                progress.advance(task)
                progress.refresh()

            write_outputs(context, tmp, advance)
            failed = [r for r in context.rule_results if r.status == "fail"]
            if failed:
                progress.stop()
                errors = report_console(width, stderr=True)  # the error's detail, laid out like check's report
                errors.print(rules_table(failed, f"{design.name}: failed design rules", errors.width))
                if not allow_drc_errors:
                    raise fail(
                        f"{design_file}: {len(failed)} design rule(s) fail ({', '.join(r.rule for r in failed)}); "
                        f"nothing written (use --allow-drc-errors to write the files anyway; "
                        f"`laminate check --verbose {design_file}` gives the full text)"
                    )
    report_console(width).print(f"built [bold]{escape(design.name)}[/] into {escape(str(target))}", highlight=False)


def _write_failure(error: LayoutError, target: Path, force: bool) -> None:
    """``--allow-drc-errors`` on a layout that does not fit: its picture (``preview.svg``,
    ``preview.png``) and the manifest."""
    from export.failure_preview import write_failure_previews
    from export.manifest import write_failure_manifest
    from laminate.app.cli.common import console
    from laminate.app.cli.output import output_folder

    with output_folder(target, "build", force) as tmp:
        write_failure_previews(error, tmp)
        write_failure_manifest(error.regions.design, tmp)
    console.print(f"wrote the layout's shortfalls, marked, into {target}/preview.svg", highlight=False, soft_wrap=True)
