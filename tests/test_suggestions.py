"""A mistyped key, choice, name, option or command is refused with the closest allowed word
("did you mean"), in one line that keeps the file, line and field (or the command and option),
exit code 2, no traceback and no usage box."""

from __future__ import annotations

import random
import subprocess
import sys

import pytest
import yaml
from typer.testing import CliRunner

from conftest import DESIGNS, REPO
from laminate.app.cli import app
from laminate.design.spec import Design
from laminate.design.suggest import did_you_mean, keys_at, values_at
from random_designs import random_design_data

runner = CliRunner()
SINGLE = DESIGNS / "single_joint.yaml"


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), start=1) if needle in line)


def _check(path) -> list[str]:
    res = runner.invoke(app, ["check", str(path)])
    assert res.exit_code == 2 and "Traceback" not in res.stderr + res.stdout
    return res.stderr.removeprefix("error: ").splitlines()


@pytest.mark.parametrize("old, new, field, says", [
    ("width_mm: 32}", "widht_mm: 32}", "linkage.chain.base.widht_mm", "unknown key 'widht_mm' (did you mean 'width_mm'?)"),
    ("seal_margin_mm: 1.5}", "seal_margn_mm: 1.5}", "linkage.chain.links[0].joint.pouch.seal_margn_mm",
     "unknown key 'seal_margn_mm' (did you mean 'seal_margin_mm'?)"),
    ("  board: arduino_mega", "  board: arduino_mgea", "hardware.board",
     "Input should be 'arduino_mega' or 'arduino_uno' (did you mean 'arduino_mega'?)"),
    ("stack: thesis", "stack: thesys", "stack", "unknown preset 'thesys' (did you mean 'thesis'?); known: thesis"),
    ("stack: thesis", "stack: thesis\njoint_model: pin_hinj", "joint_model",
     "Input should be 'pin_hinge' or 'arc_flexure' (did you mean 'pin_hinge'?)"),
])
def test_a_typo_in_the_design_names_the_closest_allowed_word(tmp_path, old, new, field, says):
    text = SINGLE.read_text().replace(old, new, 1)
    path = tmp_path / "typo.yaml"
    path.write_text(text)
    line = _line_of(text, new.splitlines()[-1].strip())
    assert f"{path}:{line}: {field}: {says}" in _check(path)


@pytest.mark.parametrize("seed", [3, 11])
def test_a_typo_deep_in_a_generated_design_names_the_closest_key(tmp_path, seed):
    """Generated chains, trees and polygons: a key mistyped in the first joint's pouch, wherever
    the linkage form puts it (a chain's links, an outline's joints)."""
    data = random_design_data(random.Random(seed))
    form = next(iter(data["linkage"]))
    joint = data["linkage"][form]["links"][0]["joint"] if form == "chain" else data["linkage"][form]["joints"][0]
    joint["pouch"]["lenght_mm"] = joint["pouch"].pop("length_mm")
    path = tmp_path / "gen.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    problems = _check(path)
    hit = [p for p in problems if p.endswith("unknown key 'lenght_mm' (did you mean 'length_mm'?)")]
    assert len(hit) == 1, problems
    assert hit[0].startswith(f"{path}:{_line_of(path.read_text(), 'lenght_mm')}: linkage.{form}.")


def test_a_word_close_to_nothing_gets_no_guess(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text(SINGLE.read_text().replace("stack: thesis", "stack: thesis\nzzzzqq: 1", 1))
    problems = _check(path)
    assert f"{path}:{_line_of(path.read_text(), 'zzzzqq')}: zzzzqq: unknown key 'zzzzqq'" in problems


def test_the_allowed_words_come_from_the_model_at_each_place():
    assert "width_mm" in keys_at(Design, ("linkage", "chain", "base"))
    assert "from_mm" in keys_at(Design, ("linkage", "outline", "joints", 2, "axis"))
    assert values_at(Design, ("stack", "layers", 0, "role")) == ["pouch", "adhesive", "rigid"]
    assert values_at(Design, ("linkage", "chain", "links", 0, "joint", "sensor", "faces", 1)) == ["top", "bottom"]
    assert did_you_mean("cirle", ["step", "sine", "circle"]) == " (did you mean 'circle'?)"
    assert did_you_mean("xyz", ["step", "sine", "circle"]) == did_you_mean(3, ["3"]) == ""


# --- options and commands ---------------------------------------------------------------------

TASKS = "step, sine, circle, points, via"


@pytest.mark.parametrize("args, line", [
    (["simulate", str(SINGLE), "--task", "cirle"],
     f"laminate simulate: option --task: 'cirle' is not one of {TASKS} (did you mean 'circle'?)"),
    (["simulate", str(SINGLE), "--task=cirle"],
     f"laminate simulate: option --task: 'cirle' is not one of {TASKS} (did you mean 'circle'?)"),
    (["check", str(SINGLE), "--jsn"], "laminate check: option --jsn: no such option (did you mean '--json'?)"),
    (["check"], "laminate check: argument DESIGN: missing (required)"),
    (["chek", str(SINGLE)], "laminate: no such command 'chek' (did you mean 'check'?)"),
    (["simulate", str(SINGLE), "--duration"], "laminate simulate: option --duration: requires an argument"),
    (["simulate", str(SINGLE), "--duration", "abc"], "laminate simulate: option --duration: input should be a valid number"),
    (["check", str(SINGLE), "--width", "5"], "laminate check: option --width: "),
])
def test_an_option_error_is_one_line_like_a_design_error(args, line):
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {line}"), res.stderr
    assert not {"╭", "│", "Usage:", "Traceback"} & set(res.stderr.split()) and "Usage:" not in res.stderr


def test_the_console_script_prints_an_option_error_on_one_line():
    """As a user runs it: a real process, stderr a pipe."""
    done = subprocess.run([sys.executable, "-m", "laminate", "simulate", str(SINGLE), "--task", "cirle"],
                          capture_output=True, text=True, cwd=REPO, check=False)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == f"error: laminate simulate: option --task: 'cirle' is not one of {TASKS} (did you mean 'circle'?)\n"


def test_help_is_still_help():
    res = runner.invoke(app, ["check", "--help"])
    assert res.exit_code == 0 and "--width" in res.stdout and "DESIGN" in res.stdout
