"""One option vocabulary: ``-o/--output`` on every command that writes, ``--force`` on every
command that writes a folder, a unit on every quantity, the library's defaults in the help; and
``laminate check`` fits an 80-column terminal, one line per joint and per rule."""

from __future__ import annotations

import inspect
import json
import re

import pytest
import typer
from typer.testing import CliRunner

from conftest import DESIGNS, REPO
from laminate.app.cli import app

runner = CliRunner()
_COMMAND = typer.main.get_command(app)
assert isinstance(_COMMAND, typer.core.TyperGroup)
CLICK: typer.core.TyperGroup = _COMMAND

WRITERS = {"build": "folder", "simulate": "folder", "reproduce": "folder", "schema": "file", "run": "folder",
           "identify": "folder", "experiment": "file", "synthesize": "folder", "serve": "folder"}

# Every option that takes a quantity, and the unit its metavar or help must name.
UNITS = {
    ("design-joint", "--angle-range"): "DEG", ("design-joint", "--torque"): "N mm",
    ("design-joint", "--torque-at"): "deg", ("design-joint", "--pressure"): "kPa",
    ("design-joint", "--max-width"): "mm", ("design-joint", "--gap"): "mm",
    ("design-joint", "--max-length"): "mm", ("design-joint", "--seal-margin"): "mm",
    ("simulate", "--freq"): "Hz", ("simulate", "--amplitude"): "degrees", ("simulate", "--step-angle"): "degrees",
    ("simulate", "--stiffness"): "N m/rad", ("simulate", "--duration"): ", s",
    ("simulate", "--voltage"): "V", ("simulate", "--radius"): "mm", ("simulate", "--points"): "mm",
    ("simulate", "--via"): "degrees", ("simulate", "--centre"): "mm", ("view", "--seconds"): "seconds",
    ("serve", "--seconds"): "seconds",
    ("run", "--freq"): "Hz", ("run", "--amplitude"): "degrees", ("run", "--stiffness"): "N m/rad",
    ("run", "--duration"): ", s", ("run", "--reset-wait"): ", s", ("experiment", "--duration"): ", s",
    ("emulate", "--silent-after"): "seconds",
    **{(command, "--width"): "columns" for command in ("check", "build", "simulate", "reproduce", "identify")},
}
DIMENSIONLESS = {("simulate", "--seed"), ("simulate", "--gravity-dir"), ("emulate", "--seed"),
                 ("simulate", "--plant-substeps"), ("simulate", "--trajectory-every"),
                 ("synthesize", "--trials"), ("synthesize", "--workers"), ("synthesize", "--seed"),
                 ("serve", "--port"), ("view", "--port")}
"""a noise seed; a direction (any length); counts of steps per control period, of periods per row; counts of
trials and of workers, a sampler's seed; TCP ports"""


def options(command: str) -> dict[str, typer.core.TyperOption]:
    return {opt: p for p in CLICK.commands[command].params if isinstance(p, typer.core.TyperOption) for opt in p.opts}


@pytest.mark.parametrize("command", sorted(CLICK.commands))
def test_writers_take_dash_o_and_output_and_nobody_takes_out(command):
    opts = options(command)
    assert "--out" not in opts
    if command in WRITERS:
        assert opts["-o"] is opts["--output"], f"{command}: -o and --output are one option"
        assert ("--force" in opts) == (WRITERS[command] == "folder")
    else:
        assert "-o" not in opts and "--output" not in opts, f"{command} writes nothing"


def test_the_old_out_spelling_points_at_output():
    res = runner.invoke(app, ["simulate", str(DESIGNS / "single_joint.yaml"), "--out", "x"])
    assert res.exit_code == 2 and "--output" in res.output


def _quantity_options() -> set[tuple[str, str]]:
    """(command, option) of every number-valued option, from the commands' signatures."""
    out = set()
    for info in app.registered_commands:
        assert info.callback is not None
        name = info.name or info.callback.__name__.replace("_", "-")
        for param in inspect.signature(info.callback).parameters.values():
            default = param.default
            if isinstance(default, typer.models.OptionInfo) and re.search(r"\b(float|int)\b", str(param.annotation)):
                assert default.param_decls is not None
                out.add((name, max(default.param_decls, key=len)))
    return out


def test_every_quantity_names_its_unit():
    quantities = _quantity_options()
    missing = quantities - set(UNITS) - DIMENSIONLESS
    assert not missing, f"options without a unit entry here: {missing}"
    for (command, option), unit in UNITS.items():
        param = options(command)[option]
        text = f"{param.metavar or ''} {param.help or ''}"
        assert unit in text, f"{command} {option}: no {unit!r} in {text!r}"


def test_design_joint_help_shows_the_librarys_defaults():
    from laminate.app.cli.design_joint import MAX_LENGTH_HELP, SEAL_MARGIN_HELP
    from laminate.joint_physics import DEFAULT_MAX_POUCH_LENGTH_MM, DEFAULT_SEAL_MARGIN_MM

    assert f"(default {DEFAULT_MAX_POUCH_LENGTH_MM:g})" in MAX_LENGTH_HELP
    assert f"(default {DEFAULT_SEAL_MARGIN_MM:g}," in SEAL_MARGIN_HELP
    # and the command really uses them when not given
    base = ["design-joint", "--angle-range", "30", "--torque", "2", "--pressure", "35", "--max-width", "12", "--yaml"]
    implicit = runner.invoke(app, base)
    explicit = runner.invoke(app, [*base, "--max-length", f"{DEFAULT_MAX_POUCH_LENGTH_MM:g}",
                                   "--seal-margin", f"{DEFAULT_SEAL_MARGIN_MM:g}"])
    assert implicit.exit_code == explicit.exit_code == 0 and implicit.stdout == explicit.stdout


# --- laminate check in 80 columns -------------------------------------------------------------


def check_output(path, *args: str) -> list[str]:
    """The report ``check --width 80`` prints (on stdout)."""
    res = runner.invoke(app, ["check", str(path), "--width", "80", *args])
    assert res.exit_code in (0, 2), res.output
    return res.stdout.splitlines()


@pytest.mark.parametrize("name", ["single_joint", "manipulator_3dof", "chain_8"])
def test_check_prints_one_line_per_joint_and_rule_in_80_columns(name, tmp_path):
    from design_examples import chain_data

    if name.startswith("chain_"):
        path = tmp_path / f"{name}.yaml"
        import yaml

        data = chain_data(int(name.split("_")[1]))
        data["linkage"]["chain"]["links"][0]["joint"]["name"] = "a_joint_name_far_too_long_to_fit_its_column"
        path.write_text(yaml.safe_dump(data))
    else:
        path = DESIGNS / f"{name}.yaml"
    lines = check_output(path)
    assert max(len(line) for line in lines) <= 80
    report = json.loads(runner.invoke(app, ["check", str(path), "--json"]).stdout)
    for rule in report["rules"]:
        matching = [line for line in lines if line.startswith(rule["rule"] + " ")]
        assert len(matching) == 1, f"{rule['rule']}: one line, got {matching}"
        assert rule["status"] in matching[0]
    rows = [line for line in lines if "→" in line]  # a joint's row names its links parent→child
    assert len(rows) == len(report["joints"]), "one line per joint"
    for joint, row in zip(report["joints"], rows, strict=True):
        name = joint["name"]
        assert row.startswith(name + " ") or (row.split()[0].endswith("…") and name.startswith(row.split()[0][:-1]))
        assert f"{joint['theta_max_deg']:+.1f}" in row


def test_check_verbose_prints_the_full_text(tmp_path):
    path = DESIGNS / "manipulator_3dof.yaml"
    report = json.loads(runner.invoke(app, ["check", str(path), "--json"]).stdout)
    text = " ".join(" ".join(check_output(path, "--verbose")).split())
    for rule in report["rules"]:
        assert " ".join(rule["message"].split()) in text and " ".join(rule["where"].split()) in text
    short = " ".join(" ".join(check_output(path)).split())
    longest = max(report["rules"], key=lambda r: len(r["where"]))
    assert longest["where"] not in short, "the one-line table shortens what does not fit"


def test_no_readme_command_uses_the_old_option_spelling():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    assert "--out " not in readme and "--out]" not in readme
