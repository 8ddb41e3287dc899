"""``laminate check``: validate a design and report on it, writing nothing."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import WIDTH_HELP

if TYPE_CHECKING:
    from laminate.layout.layers.paths import Laminate


def summary(laminate: Laminate) -> dict[str, Any]:
    """What the design is: its links, joints and layers."""
    design = laminate.design
    return {
        "design": design.name,
        "file": design.source_file,
        "content_sha256": design.content_hash,
        "links": [link.name for link in laminate.linkage.links],
        "topology": [
            {"joint": j.name, "parent": j.parent, "child": j.child, "chord_mm": round(j.chord_length_mm, 4)}
            for j in laminate.linkage.joints
        ],
        "layers": [layer.name for layer in design.layers],
    }


@app.command()
def check(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file"),
    as_json: bool = typer.Option(False, "--json", help="print the report as JSON on stdout"),
    verbose: bool = typer.Option(False, "--verbose", "-v",
                                 help="every rule's and joint's full text (wraps), not one line each"),
    width: int | None = typer.Option(None, "--width", metavar="N", min=40, help=WIDTH_HELP),
    preview: Path | None = typer.Option(
        None, "--preview", metavar="FILE.svg",
        help="also write the preview drawing there, violations and layout shortfalls marked"),
) -> None:
    """Validate a design and report on it; writes nothing (but --preview). Exit 2 when the design is bad.

    Prints the report on stdout, one line per joint and per design rule, shortened to the
    terminal's width (not to a terminal: in full); --verbose prints everything in full, --json the
    same numbers as JSON. Errors go to stderr. A layout that does not fit reports every joint and
    link that is too small, each with the fields to change.
    """
    from laminate.app.cli.common import without_cycle_collection

    with without_cycle_collection():  # its imports too
        _check(design_file, as_json, verbose, width, preview)


def _check(design_file: Path, as_json: bool, verbose: bool, width: int | None, preview: Path | None = None) -> None:
    import json

    from export.settings import setting_rows
    from laminate.app.cli.common import design_errors
    from laminate.app.cli.shortfalls import layout_failures
    from laminate.app.joint_report import joints_report
    from laminate.design.spec import load_design
    from laminate.pneumatics.pumps import sustained_pressures_kpa
    from laminate.rules import run_rules
    from laminate.whatif.laid_out import laid_out

    with design_errors():
        design = load_design(design_file)
        with layout_failures(as_json, preview):
            laminate = laid_out(design)
        setting_rows(laminate)  # a layer whose material lacks a laser setting it needs fails the build
        sustained = sustained_pressures_kpa(design)
        joints = joints_report(design, sustained)  # a pouch no longer than its gap is a located error
    results = run_rules(laminate)
    report: dict[str, Any] = {"ok": True, **summary(laminate), "joints": joints, "sustained_pressure_kpa": sustained}
    if design.hardware is not None:
        from laminate.design.hardware import calibration_advice

        report["calibration"] = calibration_advice(design.hardware, [j.name for j in design.joints])
    report["rules"] = [r.as_dict() for r in results]
    report["ok"] = not any(r.status == "fail" for r in results)
    report["shortfalls"] = []
    if preview is not None:
        from laminate.app.cli.shortfalls import write_svg

        write_svg(preview, preview_svg(laminate, results))
    if as_json:
        typer.echo(json.dumps(report, indent=2, sort_keys=True))
    else:
        _print_report(report, results, verbose, width)
    if not report["ok"]:
        raise typer.Exit(2)


def preview_svg(laminate: Laminate, results: Any) -> str:
    from export.preview import preview_canvas

    return preview_canvas(laminate, tuple(results)).svg()


def _print_report(report: dict[str, Any], results: Any, verbose: bool, width: int | None) -> None:
    from rich.markup import escape

    from laminate.app.cli.common import console as errors
    from laminate.app.cli.common import report_console
    from laminate.app.cli.tables import joints_compact, rules_table, topology_table

    name, file = report["design"], escape(str(report["file"]))
    console = report_console(width)
    if verbose:
        from laminate.app.joint_report import joints_table
        from laminate.design.spec import load_design

        console.print(topology_table(report["topology"], f"{name}: linkage"))
        console.print(joints_table(load_design(report["file"]), report["sustained_pressure_kpa"]))
    else:
        console.print(joints_compact(report["topology"], report["joints"], f"{name}: joints", console.width))
    console.print(rules_table(results, f"{name}: design rules", console.width, verbose=verbose))
    if report.get("calibration"):
        console.print(f"[yellow]bench:[/] {report['calibration']}", highlight=False)
    if not verbose:
        console.print("[dim](one line each; --verbose for the full text)[/]", highlight=False)
    if report["ok"]:
        console.print(f"[green]ok[/]: {file} is a valid design", highlight=False)
    else:
        failed = ", ".join(r.rule for r in results if r.status == "fail")
        errors.print(f"[bold red]error:[/] {file} fails design rules: {failed}", highlight=False)
