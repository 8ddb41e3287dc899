"""``laminate identify``: fit every model parameter to bench logs (:mod:`kinematics.bench.identify`),
report them with standard errors and residuals, and optionally write them into the design."""

from __future__ import annotations

import json
import math
from pathlib import Path

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, WIDTH_HELP, output_help

FULL_COVERAGE = 0.9  # a joint's sweeps covering less of its range than this are reported


@app.command()
def identify(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file with a hardware: section"),
    logs: list[Path] = typer.Argument(..., metavar="LOG.csv...", help="log.csv files of laminate run"),
    as_json: bool = typer.Option(False, "--json", help="print {joints, pump, sensors, residuals} as JSON on stdout"),
    write: bool = typer.Option(False, "--write",
                               help="write the identified values into the design's identified: blocks "
                                    "(comments and layout kept)"),
    output: Path | None = typer.Option(None, "-o", "--output", metavar="DIR",
                                       help=output_help("identification", "out/<design>_identify")),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP + "; with --write, also write the limits flagged "
                                                              "(extrapolated, or beyond the pouch geometry's stroke)"),
    width: int | None = typer.Option(None, "--width", metavar="N", min=40, help=WIDTH_HELP),
) -> None:
    """Identify the sensor lines, c_k, c_b, angle limits, pump map and pump dynamics from logs."""
    from rich.markup import escape
    from rich.table import Table

    from laminate.app.cli.common import console, design_errors, fail, report_console
    from laminate.app.cli.output import output_folder, write_manifest
    from laminate.design.spec import load_design

    with design_errors():
        design = load_design(design_file)
        from kinematics.bench.identify.fit import as_json as to_json
        from kinematics.bench.identify.fit import beyond_geometry, flagged, identified_values, program_parts
        from kinematics.bench.identify.fit import identify as fit_all
        from kinematics.bench.identify.report import report_text, write_plots
        from kinematics.bench.log import read_log
        from kinematics.bench.model import bench_model

        model = bench_model(design)
        data = [read_log(path, model.names) for path in logs]
    target = output if output is not None else Path("out") / f"{design.name}_identify"
    with output_folder(target, "identification", force) as tmp:
        try:
            results = fit_all(model, data)
        except ValueError as err:
            raise fail(f"{', '.join(map(str, logs))}: cannot identify {design.name}: {err}") from None
        payload = to_json(results)
        payload["program"] = {path.name: program_parts(log) for path, log in zip(logs, data, strict=True)}
        beyond = beyond_geometry(model, results)
        payload["beyond_geometry"] = {name: list(keys) for name, keys in beyond.items()}
        payload["not_written"] = {name: list(keys) for name, keys in flagged(model, results).items()}
        (tmp / "identify.json").write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n", encoding="utf-8")
        plots = write_plots(results, tmp)
        (tmp / "identify.md").write_text(report_text(model, results, [p.name for p in logs]), encoding="utf-8")
        write_manifest(tmp, "identification", design, f"laminate identify <{design.name}.yaml> {' '.join(p.name for p in logs)}")
    if write:
        from laminate.app.design_edit import write_identified

        with design_errors():
            write_identified(design, identified_values(results, None if force else flagged(model, results)))
    if as_json:
        typer.echo(json.dumps(payload, indent=2, sort_keys=True))
        return
    _warn_coverage(console, payload)  # stderr
    table = Table(title=f"{design.name}: identified")
    for column in ("joint", "value", "fitted", "stderr"):
        table.add_column(column, justify="left" if column in ("joint", "value") else "right")
    for name, values in payload["joints"].items():
        for key, e in values.items():
            stderr = e["stderr"]
            shown = f"{stderr:.2g}" if stderr is not None and math.isfinite(stderr) else "-"
            table.add_row(name, key, f"{e['value']:.5g}", shown)
    report = report_console(width)
    report.print(table)
    report.print("c_b_sum_nms_per_rad_psi is the damping's sum c_b0 + c_b1: the experiment does not separate the "
                 "pouches' terms (--write writes the sum at the design's split)", highlight=False)
    report.print(f"[green]wrote[/] {escape(str(target))} ({', '.join(['identify.md', 'identify.json', *plots])})"
                  + (f"; updated {escape(str(design_file))}" if write else ""), highlight=False)


def _warn_coverage(console: object, payload: dict) -> None:
    """Say what the logs did not cover: parts of the program (a run stopped early) and the limits
    the sweeps did not reach (extrapolated, so not written)."""
    say = console.print  # type: ignore[attr-defined]
    for log, parts in payload["program"].items():
        missing = [f"{name} {share:.0%}" for name, share in parts.items() if share < 1.0]
        if missing:
            say(f"[yellow]warning:[/] {log} holds only part of the identification program ({', '.join(missing)}); "
                "the values its missing parts pin down carry that in their standard errors", highlight=False)
    for joint, keys in payload["beyond_geometry"].items():
        if keys:
            say(f"[yellow]warning:[/] joint {joint!r}: {', '.join(keys)} identified beyond the pouch geometry's stroke "
                "(the fit or the reference's calibration is off): not written by --write without --force", highlight=False)
    for joint, keys in payload["not_written"].items():
        if "pump" in keys:
            say(f"[yellow]warning:[/] joint {joint!r}: no pump map fitted (the logs hold no plateaus): its values would "
                "give it Table 2's pump and channel in place of its layout's; not written by --write without --force",
                highlight=False)
    for joint, c in payload["coverage"].items():
        lo, hi = c["observed_deg"]
        if c["extrapolated"]:
            say(f"[yellow]warning:[/] joint {joint!r}: the sweeps covered {lo:.1f} to {hi:.1f} deg "
                f"({c['fraction_of_range']:.0%} of the fitted range); {', '.join(c['extrapolated'])} lie beyond it: "
                "extrapolated, not written by --write without --force", highlight=False)
        elif c["fraction_of_range"] < FULL_COVERAGE:
            say(f"joint {joint!r}: the sweeps covered {lo:.1f} to {hi:.1f} deg ({c['fraction_of_range']:.0%} of the "
                "fitted range; both limits within 5 deg of it)", highlight=False)
