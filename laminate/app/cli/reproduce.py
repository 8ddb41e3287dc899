"""``laminate reproduce``: rerun the thesis's single-joint experiments and write a report."""

from __future__ import annotations

from pathlib import Path

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, WIDTH_HELP, output_help

DEFAULT_DESIGN = Path("designs") / "single_joint.yaml"


def _default_design() -> Path:
    """designs/single_joint.yaml of the working directory, else of the source checkout."""
    if DEFAULT_DESIGN.exists():
        return DEFAULT_DESIGN
    here = Path(__file__).resolve().parents[2] / DEFAULT_DESIGN
    return here if here.exists() else DEFAULT_DESIGN


@app.command()
def reproduce(
    output: Path = typer.Option(Path("out") / "reproduce", "-o", "--output", metavar="DIR",
                                help=output_help("reproduction", "out/reproduce")),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
    design_file: Path | None = typer.Option(None, "--design", metavar="FILE",
                                               help="single-joint design (default designs/single_joint.yaml)"),
    quick: bool = typer.Option(False, "--quick", help="shorter runs and a coarser floor (for smoke tests)"),
    width: int | None = typer.Option(None, "--width", metavar="N", min=40, help=WIDTH_HELP),
) -> None:
    """Rerun the thesis's single-joint experiments and write DIR/report.md.

    Table 3, the step to theta = pi/3 with k = 1 N m/rad, chapter 4 angle control, the
    estimator comparison, and the beyond-thesis controller with its voltage-limited floor.
    """
    from rich.markup import escape
    from rich.table import Table

    from kinematics.sim.design_plant import design_joint_plant
    from kinematics.studies.report import write_report
    from kinematics.studies.reproduce import run_reproduction
    from kinematics.studies.results import QUICK_SETTINGS, ReproduceSettings
    from laminate.app.cli.common import console, design_errors, fail, report_console
    from laminate.app.cli.output import output_folder, write_manifest
    from laminate.design.spec import load_design

    path = design_file if design_file is not None else _default_design()
    with design_errors():
        design = load_design(path)
        if len(design.joints) != 1:
            raise fail(f"{path}: the reproduction needs a single-joint design; {design.name!r} has {len(design.joints)} joints")
        plant = design_joint_plant(design)
    settings = QUICK_SETTINGS if quick else ReproduceSettings()
    with output_folder(output, "reproduction", force) as tmp:  # a folder it may not write is refused first
        with console.status("running the reproduction..."):
            rep = run_reproduction(plant, settings)
        write_report(rep, tmp)
        write_manifest(tmp, "reproduction", design, f"laminate reproduce --design <{design.name}.yaml>")
    console = report_console(width)  # the results on stdout; the spinner and errors were on stderr
    table = Table(title="Table 3 (thesis 5.4): RMS tracking error, constant stiffness 1 N m/rad")
    for col in ("frequency", "angle (rad) ours", "thesis", "stiffness (N m/rad) ours", "thesis", "preview angle (rad)"):
        table.add_column(col, justify="right")
    for row in rep.table3:
        preview = rep.beyond_at(row.freq_hz)
        table.add_row(
            f"{row.freq_hz:g} Hz",
            f"{row.rms_angle_error_rad:.4f}",
            f"{row.thesis_angle_rad:.3f}" if row.thesis_angle_rad is not None else "-",
            f"{row.rms_stiffness_error:.2e}",
            f"{row.thesis_stiffness:.3f}" if row.thesis_stiffness is not None else "-",
            f"{preview.preview_angle_rad:.2e}" if preview is not None else "-",
        )
    console.print(table)
    est = rep.estimator
    console.print(f"estimator RMS: deterministic (15) {est.deterministic_rms_deg:.3f} deg, "
                  f"Bayes filter {est.filter_rms_deg:.3f} deg (thesis 0.87 deg)")
    for r in rep.floor:
        console.print(f"voltage-limited floor {r.freq_hz:g} Hz: {r.floor_angle_rad:.2e} rad")
    console.print(f"[green]wrote[/] {escape(str(output / 'report.md'))}", highlight=False)
