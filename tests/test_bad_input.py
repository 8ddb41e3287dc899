"""Bad designs: each gives exit code 2, names the file and the field or line, shows no traceback
and writes nothing, from both ``laminate build`` and ``laminate check``."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from conftest import DESIGNS, REPO
from laminate.app.cli import app

SINGLE = (DESIGNS / "single_joint.yaml").read_text()
MANIPULATOR = (DESIGNS / "manipulator_3dof.yaml").read_text()

OUTLINE = """\
name: two_links
linkage:
  outline:
    points_mm: [[0, 0], [90, 0], [90, 36], [0, 36]]
    links:
      - {name: base, at_mm: [10, 18]}
      - {name: arm, at_mm: [80, 18]}
    base: base
    joints:
      - name: hinge
        gap_mm: 1.0
        pouch: {length_mm: 8, width_mm: 9}
        axis: {from_mm: [45, 0], to_mm: [45, 36]}
"""

THESIS_LAYERS = """\
stack:
  layers:
    - {name: pouch_top, role: pouch, material: tpu, thickness_mm: 0.045, plies: 2}
    - {name: adhesive_top, role: adhesive, material: silicone_adhesive, thickness_mm: 0.05}
    - {name: fr4, role: rigid, material: MATERIAL, thickness_mm: 0.254}
    - {name: adhesive_bottom, role: adhesive, material: silicone_adhesive, thickness_mm: 0.05}
    - {name: pouch_bottom, role: pouch, material: tpu, thickness_mm: 0.045, plies: 2}
"""


def replace_once(text: str, old: str, new: str) -> str:
    assert text.count(old) >= 1, old
    return text.replace(old, new, 1)


def chain_turning_back() -> str:
    """A chain whose links turn 80 degrees at each joint until it runs back over the base."""
    links = [
        {"name": f"l{i}", "length_mm": 40, "heading_deg": 80,
         "joint": {"name": f"j{i}", "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 9}}}
        for i in range(1, 6)
    ]
    data = {"name": "curl", "linkage": {"chain": {"base": {"name": "base", "length_mm": 40, "width_mm": 34}, "links": links}}}
    return yaml.safe_dump(data, sort_keys=False)


@dataclass(frozen=True)
class Case:
    text: str | None
    """the design file's text; None: no file at all"""
    says: tuple[str, ...]
    """what the message must contain (the field path first, where there is one)"""
    line_of: str | None = None
    """a text on the line the message must name (its first occurrence, or ``occurrence``)"""
    occurrence: int = 1


CASES: dict[str, Case] = {
    "malformed YAML": Case(
        replace_once(SINGLE, "length_mm: 40\n", "length_mm: 40: 41\n"),
        ("malformed YAML",), line_of="length_mm: 40: 41",
    ),
    "unsafe YAML tag": Case(
        replace_once(SINGLE, "name: single_joint", "name: !!python/object/apply:os.getcwd []"),
        ("malformed YAML",), line_of="!!python",
    ),
    "unknown key": Case(
        replace_once(SINGLE, "seal_margin_mm: 1.5", "seal_margin_mm: 1.5, lenght_mm: 3"),
        ("linkage.chain.links[0].joint.pouch.lenght_mm", "unknown key 'lenght_mm'"), line_of="lenght_mm",
    ),
    "missing field": Case(
        replace_once(SINGLE, "          gap_mm: 1.5\n", ""),
        ("linkage.chain.links[0].joint.gap_mm", "required"), line_of="joint:",
    ),
    "wrong type": Case(
        replace_once(SINGLE, "length_mm: 40\n", "length_mm: forty\n"),
        ("linkage.chain.links[0].length_mm", "number"), line_of="length_mm: forty",
    ),
    "negative size": Case(
        replace_once(SINGLE, "gap_mm: 1.5", "gap_mm: -1.5"),
        ("linkage.chain.links[0].joint.gap_mm", "greater than 0"), line_of="gap_mm: -1.5",
    ),
    "zero size": Case(
        replace_once(SINGLE, "width_mm: 32", "width_mm: 0"),
        ("linkage.chain.base.width_mm", "greater than 0"), line_of="width_mm: 0",
    ),
    "pouch wider than its link": Case(
        replace_once(SINGLE, "width_mm: 12,", "width_mm: 40,"),
        ("linkage.chain.links[0].joint", "'joint'", "too narrow"), line_of="joint:",
    ),
    "axis line outside the outline": Case(
        replace_once(OUTLINE, "axis: {from_mm: [45, 0], to_mm: [45, 36]}", "axis: {from_mm: [120, 0], to_mm: [120, 36]}"),
        ("linkage.outline.joints[0].axis", "'hinge'", "does not cross the outline"), line_of="axis:",
    ),
    "duplicate joint names": Case(
        replace_once(MANIPULATOR, "name: j3", "name: j1"),
        ("linkage.chain.links[2].joint.name", "duplicate joint name 'j1'"), line_of="name: j1", occurrence=2,
    ),
    "unknown material": Case(
        replace_once(SINGLE, "stack: thesis\n", THESIS_LAYERS.replace("MATERIAL", "unobtainium")),
        ("stack.layers[2].material", "unknown material 'unobtainium'"), line_of="unobtainium",
    ),
    "unknown fixture plate material": Case(
        replace_once(SINGLE, "stack: thesis\n", "stack: thesis\nfixtures:\n  plate: {material: plywood}\n"),
        ("fixtures.plate.material", "unknown plate material 'plywood'"), line_of="plate:",
    ),
    "plate material that cannot be scored": Case(
        replace_once(SINGLE, "stack: thesis\n", "stack: thesis\nfixtures:\n  plate: {material: silicone_adhesive}\n"),
        ("fixtures.plate.material", "needs laser settings for mark"), line_of="plate:",
    ),
    "base link missing": Case(
        replace_once(OUTLINE, "    base: base\n", "    base: root\n"),
        ("linkage.outline.base", "'root'"), line_of="base: root",
    ),
    "file not found": Case(None, ("file not found",)),
    "empty file": Case("", ("empty",)),
    "only comments": Case("# nothing here\n", ("empty",)),
    "not a mapping": Case("- name: x\n- name: y\n", ("mapping",), line_of="- name: x"),
    "links overlapping": Case(
        chain_turning_back(),
        ("linkage.chain.links[", "overlap"),
    ),
    "chain axes crossing inside a link": Case(
        replace_once(replace_once(MANIPULATOR, "length_mm: 40\n", "length_mm: 12\n"), "axis_deg: 55", "axis_deg: 30"),
        ("linkage.chain.links[2].joint", "'j2'", "'j3'", "cross"), line_of="joint:", occurrence=3,
    ),
    "outline gaps crossing inside a link": Case(
        replace_once(
            OUTLINE.replace("{name: arm, at_mm: [80, 18]}", "{name: arm, at_mm: [80, 18]}\n      - {name: tip, at_mm: [85, 3]}"),
            "        axis: {from_mm: [45, 0], to_mm: [45, 36]}\n",
            "        axis: {from_mm: [45, 0], to_mm: [45, 36]}\n"
            "      - {name: wrist, gap_mm: 1.0, pouch: {length_mm: 8, width_mm: 9}, axis: {from_mm: [40, 0], to_mm: [90, 20]}}\n",
        ),
        ("linkage.outline.joints[1]", "'hinge'", "'wrist'", "cross"), line_of="name: wrist",
    ),
    "axis too oblique to its link": Case(
        replace_once(MANIPULATOR, "axis_deg: 55", "axis_deg: 10"),
        ("linkage.chain.links[1].joint.axis_deg", "'j2'", "20 deg"), line_of="axis_deg: 10",
    ),
    "link point in no link": Case(
        replace_once(OUTLINE, "at_mm: [80, 18]", "at_mm: [45, 18]"),
        ("linkage.outline.links", "'arm'", "lies in no link"),
    ),
    "stack without a rigid layer": Case(
        replace_once(SINGLE, "stack: thesis\n",
                     THESIS_LAYERS.replace("role: rigid", "role: adhesive").replace("MATERIAL", "fr4")),
        ("stack.layers", "rigid"), line_of="layers:",
    ),
    "unknown preset": Case(
        replace_once(SINGLE, "stack: thesis", "stack: popupcad"),
        ("stack", "unknown preset 'popupcad'"), line_of="stack: popupcad",
    ),
    "material without a laser setting a layer needs": Case(
        replace_once(SINGLE, "stack: thesis\n", THESIS_LAYERS.replace("MATERIAL", "fr4_uncut")
                     + "materials:\n  fr4_uncut:\n    density_kg_m3: 1850\n    laser:\n"
                       "      mark: {power_pct: 10, speed_pct: 50, ppi: 500}\n"),
        ("materials.fr4_uncut.laser", "'cut'"), line_of="    laser:",
    ),
}


def expected_line(case: Case) -> int | None:
    if case.line_of is None:
        return None
    assert case.text is not None, "a line is named only in a file's text"
    hits = [i for i, line in enumerate(case.text.splitlines(), start=1) if case.line_of in line]
    return hits[case.occurrence - 1]


@pytest.fixture
def design_file(tmp_path):
    def write(case: Case) -> Path:
        path = tmp_path / "design.yaml"
        if case.text is not None:
            path.write_text(case.text, encoding="utf-8")
        return path
    return write


@pytest.mark.parametrize("command", ["build", "check"])
@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_exits_2_with_a_located_message_and_writes_nothing(name, command, design_file, tmp_path, monkeypatch):
    case = CASES[name]
    path = design_file(case)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [command, str(path)] + (["-o", str(tmp_path / "out")] if command == "build" else [])
    result = CliRunner().invoke(app, args)
    output = result.output
    assert result.exit_code == 2, output
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in output
    assert output.lstrip().startswith("error:")
    assert str(path) in output, "the message names the file"
    for text in case.says:
        assert text in output, f"{text!r} not in {output!r}"
    line = expected_line(case)
    if line is not None:
        assert f"{path}:{line}:" in output, f"line {line} not named in {output!r}"
    assert sorted(p.name for p in tmp_path.iterdir()) == before, "nothing is written"


def test_every_problem_in_a_file_is_reported_at_once(tmp_path):
    text = replace_once(replace_once(SINGLE, "gap_mm: 1.5", "gap_mm: 0"), "length_mm: 40\n", "length_mm: -40\n")
    path = tmp_path / "two.yaml"
    path.write_text(text)
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2
    assert "linkage.chain.links[0].joint.gap_mm" in result.output
    assert "linkage.chain.links[0].length_mm" in result.output


@pytest.mark.parametrize("name", ["unknown key", "file not found"])
def test_bad_input_in_a_real_process_prints_no_traceback(name, tmp_path):
    case = CASES[name]
    path = tmp_path / "design.yaml"
    if case.text is not None:
        path.write_text(case.text)
    out = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-m", "laminate", "build", str(path), "-o", str(out)],
        capture_output=True, text=True, cwd=REPO, timeout=60, check=False,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr + result.stdout
    assert all(text in result.stderr for text in case.says)
    assert not out.exists()


# Designs that make geometry, but geometry the laser and films cannot make: the design rules
# refuse them, with the same exit code, and nothing is written.
UNMAKEABLE = {
    # joints 10 mm apart, pouches 8 mm long with 1.5 mm seals: the seal bands of j1 and j2 overlap
    "pouches of neighbouring joints overlap": (
        replace_once(MANIPULATOR, "length_mm: 34\n", "length_mm: 10\n").replace("          axis_deg: 55\n", ""),
        "rule",
    ),
    # 20 mm holes in a 10 mm frame cut into the moat
    "alignment holes larger than the frame": (
        SINGLE + "fixtures: {alignment_hole_diameter_mm: 20, frame_margin_mm: 10}\n",
        "hole_edge",
    ),
}


@pytest.mark.parametrize("command", ["build", "check"])
@pytest.mark.parametrize("name", list(UNMAKEABLE))
def test_unmakeable_designs_fail_the_design_rules(name, command, tmp_path, monkeypatch):
    text, says = UNMAKEABLE[name]
    path = tmp_path / "design.yaml"
    path.write_text(text)
    monkeypatch.chdir(tmp_path)
    args = [command, str(path)] + (["-o", str(tmp_path / "out")] if command == "build" else [])
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.output
    assert says in result.output.replace("\n", " ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.yaml"]


@pytest.mark.parametrize("text, line, message", [
    ("name: d\nname: e\n", 2, "duplicate key 'name' (first given on line 1)"),
    ("name: d\nlinkage:\n  chain:\n    base: {name: universe, length_mm: 40, width_mm: 32}\n"
     "    links: [{name: a, length_mm: 40, joint: {name: j, gap_mm: 1, pouch: {length_mm: 8, width_mm: 9}}}]\n",
     4, "reserved"),
    ("name: d\nlinkage:\n  chain:\n    base: {length_mm: 40, width_mm: 32}\n"
     "    links: [{name: a, length_mm: 40, joint: {name: j, gap_mm: .nan, pouch: {length_mm: 8, width_mm: 9}}}]\n",
     5, "finite number"),
])
def test_duplicate_keys_reserved_names_and_nan_are_refused(tmp_path, text, line, message):
    path = tmp_path / "d.yaml"
    path.write_text(text)
    res = CliRunner().invoke(app, ["build", str(path), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert f"{path}:{line}:" in res.stderr and message in res.stderr
    assert not (tmp_path / "out").exists()


def test_end_effector_off_its_link_is_refused(tmp_path):
    data = yaml.safe_load((DESIGNS / "manipulator_3dof.yaml").read_text())
    data["end_effector"] = {"link": "link3", "at_mm": [500.0, 500.0]}
    path = tmp_path / "ee.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    res = CliRunner().invoke(app, ["check", str(path)])
    assert res.exit_code == 2
    assert "end_effector.at_mm" in res.stderr and "outside its link 'link3'" in res.stderr
    line = next(i for i, text in enumerate(path.read_text().splitlines(), start=1) if text.strip().startswith("at_mm"))
    assert f"{path}:{line}:" in res.stderr
