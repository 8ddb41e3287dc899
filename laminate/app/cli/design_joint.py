"""``laminate design-joint``: propose a pouch and gap for an angle range and a torque."""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import typer

from laminate.app.cli.app import app

EXIT_NOT_MET = 1
"""Exit code when no pouch within the bounds meets every target (the best attempt is printed)."""

# Shown in --help; the values themselves come from the library (laminate.joint_physics), which
# this module does not import so that `laminate --help` stays fast. tests/test_design_joint.py
# holds the two equal.
MAX_LENGTH_HELP = "longest pouch interior across the gap, mm (default 40)"
SEAL_MARGIN_HELP = "bonded band around the pouch interior, mm (default 1.5, as in the spec)"


class Model(str, Enum):
    pin_hinge = "pin_hinge"
    arc_flexure = "arc_flexure"


@app.command("design-joint")
def design_joint(
    angle_range: float = typer.Option(..., "--angle-range", metavar="DEG", min=0.0, max=180.0,
                                      help="the joint must bend at least DEG each way (range -DEG..+DEG)"),
    torque: float = typer.Option(..., "--torque", metavar="NMM", min=0.0,
                                 help="torque each pouch must give at --pressure (blocked, unless --torque-at), N mm"),
    torque_at: float = typer.Option(0.0, "--torque-at", metavar="DEG", min=0.0, max=180.0,
                                    help="bend at which --torque must hold, deg (0: blocked, as `laminate check` reports)"),
    pressure: float = typer.Option(..., "--pressure", metavar="KPA", min=0.0, max=1000.0,
                                   help="pressure the torque is met at, kPa (becomes rated_pressure_kpa)"),
    max_width: float = typer.Option(..., "--max-width", metavar="MM", min=0.0,
                                    help="room along the joint axis for the whole pouch, seal margins included, mm"),
    gap: float | None = typer.Option(None, "--gap", metavar="MM", min=0.0,
                                     help="fix the gap, mm (default: the narrowest gap that works)"),
    max_length: float | None = typer.Option(None, "--max-length", metavar="MM", min=0.0, help=MAX_LENGTH_HELP),
    seal_margin: float | None = typer.Option(None, "--seal-margin", metavar="MM", min=0.0, max=50.0,
                                             help=SEAL_MARGIN_HELP),
    model: Model | None = typer.Option(None, "--model", help="hinge kinematics (default: the design's, else pin_hinge)"),
    design_file: Path | None = typer.Option(None, "--design", metavar="FILE",
                                            help="take the layer stack (and default model) from this design"),
    stack: str = typer.Option("thesis", "--stack", help="built-in stack preset when no --design"),
    name: str = typer.Option("j1", "--name", help="joint name in the YAML block"),
    as_yaml: bool = typer.Option(False, "--yaml", help="print the proposal as a YAML joint block on stdout"),
) -> None:
    """Propose pouch length, width and gap for an angle range and a blocked torque.

    The search (scipy.optimize) takes the narrowest gap that admits the targets, then the smallest pouch footprint (interior plus seal margins) on it, rounded up to 0.1 mm and analysed forward with the pouch model `laminate check` uses. --max-width is the whole pouch along the axis, seal margins included, so the interior is at most MAX_WIDTH - 2 SEAL_MARGIN wide. The torque target is the blocked torque (at the flat joint, tension clamped at 1 % contraction, as `laminate check` reports) unless --torque-at names a bend; the table also shows the peak torque and the torque left at the end of the range.

    Exit codes: 0 every target met; 1 a target cannot be met within the bounds: the message names it, and the best attempt (which still meets every other target) is printed, and emitted with --yaml; 2 bad input.
    """  # noqa: E501 - typer keeps a docstring's line breaks in --help: one paragraph, one line
    import math

    from laminate.app.cli.common import console, design_errors, fail, report_console
    from laminate.app.cli.joint_proposal import joint_block, print_proposal, yaml_text
    from laminate.design.spec import ChainJoint, load_design
    from laminate.design.stack import PRESETS
    from laminate.joint_physics import (
        DEFAULT_MAX_POUCH_LENGTH_MM,
        DEFAULT_SEAL_MARGIN_MM,
        M_PER_MM,
        MIN_GAP_MM,
        NMM_PER_NM,
        PA_PER_KPA,
        JointTargets,
        pouch_offsets_m,
        propose_joint,
    )

    if design_file is not None:
        with design_errors():
            design = load_design(design_file)
        layers, default_model = design.layers, design.joint_model
    else:
        if stack not in PRESETS:
            raise fail(f"unknown stack {stack!r}; known: {', '.join(PRESETS)}")
        layers, default_model = PRESETS[stack], "pin_hinge"
    max_length = DEFAULT_MAX_POUCH_LENGTH_MM if max_length is None else max_length
    seal_margin = DEFAULT_SEAL_MARGIN_MM if seal_margin is None else seal_margin
    targets = JointTargets(
        angle_rad=math.radians(angle_range),
        torque_nm=torque / NMM_PER_NM,
        pressure_pa=pressure * PA_PER_KPA,
        max_width_m=max_width * M_PER_MM,
        offsets_m=pouch_offsets_m(layers),
        model=model.value if model is not None else default_model,
        seal_margin_m=seal_margin * M_PER_MM,
        gap_m=None if gap is None else gap * M_PER_MM,
        max_length_m=max_length * M_PER_MM,
        torque_angle_rad=math.radians(torque_at),
    )
    problems = targets.problems()
    if problems:
        raise fail("; ".join(problems))
    if gap is not None and gap < MIN_GAP_MM:
        # allowed (the spec only needs a positive gap), but not what the search would propose
        console.print(f"[bold yellow]warning:[/] --gap {gap:g} mm is below the {MIN_GAP_MM:g} mm the search "
                      "proposes at least: a slot that narrow may char and not release cleanly", highlight=False)
    proposal = propose_joint(targets)
    block = joint_block(proposal, name)
    try:
        ChainJoint.model_validate(block)
    except ValueError as err:  # a bound the search should have respected: say so plainly
        raise fail(f"the proposal does not validate as a joint: {err}") from None

    print_proposal(report_console(stderr=as_yaml), proposal, console)  # stdout, unless the YAML has it
    if as_yaml:
        typer.echo(yaml_text(proposal, block), nl=False)
    if proposal.unmet:
        raise typer.Exit(EXIT_NOT_MET)
