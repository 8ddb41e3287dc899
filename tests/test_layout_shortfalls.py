"""Every layout shortfall in one run, each with a fix: ``laminate check`` names every joint too
narrow (not just the first), the links that bind it and the field and value to write; written
into the file with the round-trip editor, those fixes make ``check`` pass. ``check --json``
lists them, ``check --preview`` and ``build --allow-drc-errors`` draw them."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from conftest import DESIGNS
from design_examples import chain_data
from laminate.app.cli import app
from laminate.app.design_edit import patched_fields
from laminate.design.spec import design_from_data, load_design
from laminate.layout.base.joint_sizes import group_mm
from laminate.layout.build import build_laminate
from laminate.layout.lanes.shortfalls import LayoutError
from laminate.whatif.laid_out import laid_out
from laminate.whatif.shortfall import all_fixes
from random_designs import random_chain

runner = CliRunner()
SVG = "{http://www.w3.org/2000/svg}"

# A three-joint arm whose links are each a few millimetres too narrow for the pouch group
# (23.5 mm along the axis with the default sensor) and the channels passing beside it.
ARM = """\
# three joints, every one too narrow
name: narrow_arm
stack: thesis
linkage:
  chain:
    base: {name: base, length_mm: 40, width_mm: 26}
    links:
      - name: upper
        length_mm: 34
        width_mm: 26
        joint:
          name: shoulder
          gap_mm: 1.0
          pouch: {length_mm: 8, width_mm: 9}
      - name: fore
        length_mm: 40
        width_mm: 24   # narrower still
        joint:
          name: elbow
          axis_deg: 60
          gap_mm: 1.0
          pouch: {length_mm: 8, width_mm: 9}
      - name: hand
        length_mm: 34
        width_mm: 22
        heading_deg: 20
        joint:
          name: wrist
          gap_mm: 1.0
          pouch: {length_mm: 8, width_mm: 9}
"""
JOINTS = ("shoulder", "elbow", "wrist")


def _check(path: Path, *options: str) -> Any:
    return runner.invoke(app, ["check", str(path), *options])


def _fixes(report: dict[str, Any], skip: str | None = None) -> list[tuple[tuple[str | int, ...], Any]]:
    """The first fix of every shortfall in ``report`` (``check --json``) but ``skip``'s, in order."""
    return [(tuple(c["path"]), c["value"]) for s in report["shortfalls"] if s["joint"] != skip
            for c in s["fixes"][0]["changes"]]


def test_three_joints_too_narrow_are_all_reported_by_one_check_each_with_a_fix_that_makes_it_pass(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(ARM, encoding="utf-8")
    result = _check(path)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert [re.findall(r"joint '(\w+)' is too narrow", line) for line in lines[:3]] == [[j] for j in JOINTS], result.stderr
    # each line names the file, line and field of its joint, the binding links and a field to set
    assert lines[0].startswith(f"error: {path}:11: linkage.chain.links[0].joint: ")
    assert "links 'base' and 'upper'" in lines[0] and "links 'upper' and 'fore'" in lines[1]
    assert "links 'fore' and 'hand'" in lines[2]
    for line in lines[:3]:
        assert re.search(r"mm missing along the axis: make link '\w+' [0-9.]+ mm wider .*\(linkage\.chain\.", line), line
        assert "pouch.width_mm: " in line and "sensor.width_mm: " in line and "sensor.faces: []" in line
    assert "3 layout shortfall(s); to fix them all at once, set linkage.chain." in lines[3]

    report = json.loads(_check(path, "--json").stdout)
    assert report["ok"] is False
    assert [s["joint"] for s in report["shortfalls"]] == list(JOINTS)
    assert [s["line"] for s in report["shortfalls"]] == [11, 18, 27]
    for shortfall in report["shortfalls"]:
        assert shortfall["kind"] == "joint" and shortfall["direction"] == "along" and shortfall["missing_mm"] > 0
        assert all(c["field"].endswith("width_mm") for c in shortfall["fixes"][0]["changes"])
    assert report["fix_all_fits"] is True
    fix_all = {tuple(c["path"]): c["value"] for c in report["fix_all"]}
    for field, value in _fixes(report):  # every joint's first fix is in it, at least as wide
        assert fix_all[field] >= value

    # leaving out any one joint's fix leaves exactly that joint too narrow
    for joint in JOINTS:
        partial = tmp_path / f"without_{joint}.yaml"
        partial.write_text(patched_fields(ARM, _fixes(report, skip=joint)), encoding="utf-8")
        again = json.loads(_check(partial, "--json").stdout)
        assert joint in [s["joint"] for s in again["shortfalls"]], again
    # all of them: check passes, and the comments are still in the file
    fixed = tmp_path / "fixed.yaml"
    fixed.write_text(patched_fields(ARM, _fix_all(report)), encoding="utf-8")
    passed = _check(fixed)
    assert passed.exit_code == 0, passed.output
    assert "# narrower still" in fixed.read_text(encoding="utf-8")


def _fix_all(report: dict[str, Any]) -> list[tuple[tuple[str | int, ...], Any]]:
    return [(tuple(c["path"]), c["value"]) for c in report["fix_all"]]


@pytest.mark.parametrize(("name", "joints"), [
    ("narrow_generated_chain", ["j1", "j2", "j3", "j4", "j5", "j6"]),
    ("narrow_generated_chain_2", ["j2", "j3"]),
])
def test_the_fixes_of_a_generated_chain_whose_widened_link_moves_its_neighbour_still_fit(name, joints):
    """A link widened for one joint moves its neighbour's region (by 0.07 mm in the first; in the
    second, each least fix leaves the other joint short in turn): the layout rebuilt with the
    first fixes finds it, and the changes fixing all of them fix that too."""
    path = Path(__file__).parent / "designs" / f"{name}.yaml"
    design = load_design(path)
    with pytest.raises(LayoutError) as raised:
        laid_out(design)
    err = raised.value
    assert [s.joint for s in err.shortfalls] == joints
    assert err.fix_all_fits
    merged = dict(all_fixes(err))
    for shortfall in err.shortfalls:  # widths only grow
        for field, value in shortfall.fixes[0].changes:
            later = merged[field]
            assert isinstance(value, float) and isinstance(later, float) and later >= value
    text = path.read_text(encoding="utf-8")
    build_laminate(design_from_data(yaml.safe_load(patched_fields(text, all_fixes(err)))))


def _svg_groups(path: Path) -> dict[str, ET.Element]:
    return {g.get("id", ""): g for g in ET.parse(path).getroot().iter(f"{SVG}g")}


def test_check_preview_draws_the_links_and_marks_every_failing_joint(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(ARM, encoding="utf-8")
    picture = tmp_path / "failed.svg"
    assert _check(path, "--preview", str(picture)).exit_code == 2
    groups = _svg_groups(picture)
    assert len(list(groups["links"].iter(f"{SVG}polyline"))) == 4  # base, upper, fore, hand
    assert len(list(groups["gaps"].iter(f"{SVG}polyline"))) == 3
    assert len(list(groups["SHORTFALL"].iter(f"{SVG}polygon"))) == 3
    for joint in JOINTS:
        label = "".join(groups[f"SHORTFALL_{joint}"].itertext()).strip()
        assert label.startswith(f"{joint}: ") and "mm missing along the axis" in label and "width_mm" in label
    # a design that fits: the build's own preview, its layers' groups
    good = tmp_path / "good.svg"
    assert _check(DESIGNS / "single_joint.yaml", "--preview", str(good)).exit_code == 0
    assert any(name.startswith("pouch_top_") for name in _svg_groups(good))


def test_build_with_allow_drc_errors_writes_the_failure_preview_and_nothing_else(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(ARM, encoding="utf-8")
    refused = runner.invoke(app, ["build", str(path), "-o", str(tmp_path / "plain")])
    assert refused.exit_code == 2 and not (tmp_path / "plain").exists()
    assert refused.stderr.count("is too narrow") == 3
    out = tmp_path / "out"
    result = runner.invoke(app, ["build", str(path), "-o", str(out), "--allow-drc-errors"])
    assert result.exit_code == 2
    assert result.stderr.count("is too narrow") == 3
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "preview.png", "preview.svg"]
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["layout_fits"] is False and sorted(manifest["files"]) == ["preview.png", "preview.svg"]
    assert len(list(_svg_groups(out / "preview.svg")["SHORTFALL"].iter(f"{SVG}polygon"))) == 3
    # the output is a build's: fixed, the same folder takes the full build
    path.write_text(patched_fields(ARM, _fix_all(json.loads(_check(path, "--json").stdout))), encoding="utf-8")
    rebuilt = runner.invoke(app, ["build", str(path), "-o", str(out)])
    assert rebuilt.exit_code == 0, rebuilt.output
    assert (out / "cut").is_dir()


# --- generated chains made too narrow at random joints --------------------------------------


# How much longer along the axis a chosen joint's pouch is made than its links leave room for, mm.
EXTRA_POUCH_MM = (2.0, 6.0)


@settings(max_examples=10, derandomize=True, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(rng=st.randoms(use_true_random=False), data=st.data())
def test_generated_chains_too_narrow_at_random_joints_report_all_and_their_fixes_pass(tmp_path_factory, rng, data):
    chain = random_chain(rng)
    links = chain["linkage"]["chain"]["links"]
    chosen = data.draw(st.sets(st.integers(0, len(links) - 1), min_size=1), label="too narrow")
    room = _room(chain)
    for k in chosen:  # a wider pouch along the axis: only this joint's group grows
        joint = links[k]["joint"]
        joint["pouch"]["width_mm"] = round(joint["pouch"]["width_mm"] + room[joint["name"]]
                                           + data.draw(st.floats(*EXTRA_POUCH_MM), label=f"extra {k}"), 2)
    note(json.dumps(chain))
    folder = tmp_path_factory.mktemp("chain")
    path = folder / "chain.yaml"
    text = yaml.safe_dump(chain, sort_keys=False)
    path.write_text(text, encoding="utf-8")
    result = _check(path, "--json")
    assert result.exit_code == 2
    report = json.loads(result.stdout)
    names = {links[k]["joint"]["name"] for k in chosen}
    assert {s["joint"] for s in report["shortfalls"]} == names
    # each has a fix; the first needs a change (a later one may fit with the earlier fixes made)
    assert all(s["fixes"] for s in report["shortfalls"]) and report["shortfalls"][0]["fixes"][0]["changes"], report
    path.write_text(patched_fields(text, _fix_all(report)), encoding="utf-8")
    passed = _check(path)
    assert passed.exit_code == 0, passed.output


def _room(chain: dict[str, Any]) -> dict[str, float]:
    """joint -> how much longer along the axis its pouch group could be and still fit, mm: what
    the lane plan leaves beside it."""
    design = design_from_data(chain)
    laminate = build_laminate(design)
    return {name: layout.free_s_range[1] - layout.free_s_range[0] - group_mm(design, layout.joint.spec)
            for name, layout in laminate.layouts.items()}


STRIP = """\
name: narrow_strip
linkage:
  outline:
    points_mm: [[0, 0], [130, 0], [130, 21], [0, 21]]
    base: base
    links: [{name: base, at_mm: [10, 10]}, {name: mid, at_mm: [75, 10]}, {name: tip, at_mm: [120, 10]}]
    joints:
      - {name: j1, gap_mm: 1.0, pouch: {length_mm: 8, width_mm: 9}, axis: {from_mm: [40, -5], to_mm: [44, 30]}}
      - {name: j2, gap_mm: 1.0, pouch: {length_mm: 8, width_mm: 9}, axis: {from_mm: [90, -5], to_mm: [90, 30]}}
"""


def test_an_outline_too_narrow_names_its_points_and_moving_them_as_told_makes_check_pass(tmp_path):
    path = tmp_path / "strip.yaml"
    path.write_text(STRIP, encoding="utf-8")
    report = json.loads(_check(path, "--json").stdout)
    assert [s["joint"] for s in report["shortfalls"]] == ["j1", "j2"]
    for shortfall in report["shortfalls"]:
        assert shortfall["outline_points"], shortfall  # the edges that bound it
        first = shortfall["fixes"][0]
        assert all(c["field"].startswith("linkage.outline.points_mm[") for c in first["changes"]), first
    fixed = tmp_path / "fixed.yaml"
    fixed.write_text(patched_fields(STRIP, _fix_all(report)), encoding="utf-8")
    passed = _check(fixed)
    assert passed.exit_code == 0, passed.output


def test_the_readme_width_budget_is_exactly_what_a_square_chain_needs():
    """README: 23.5 mm of pouch group with the default sensor, 2.1 mm per passing channel and two
    bonds: 29.7, 27.6 and 25.5 mm across a 3-joint chain's links fit; 0.02 mm less at any link
    leaves its joint 0.02 mm short, and only that joint."""
    data = chain_data(3, oblique=False)
    chain = data["linkage"]["chain"]
    links = [chain["base"], *chain["links"]]
    for link, width in zip(links, (29.7, 29.7, 27.6, 25.5), strict=True):
        link["width_mm"] = width
    build_laminate(design_from_data(data))
    for k, joint in enumerate(("j1", "j1", "j2", "j3")):
        links[k]["width_mm"] -= 0.02
        with pytest.raises(LayoutError) as err:
            build_laminate(design_from_data(data))
        assert [(s.joint, s.missing_mm) for s in err.value.shortfalls] == [(joint, 0.02)]
        links[k]["width_mm"] += 0.02


NOTCHED = """\
name: notched_mid
channels: {width_mm: 1.0}
linkage:
  outline:
    points_mm: [[0, 0], [60, 0], [60, 33.5], [64, 33.5], [64, 0], [130, 0], [130, 36], [0, 36]]
    links: [{name: base, at_mm: [10, 18]}, {name: mid, at_mm: [75, 18]}, {name: tip, at_mm: [120, 18]}]
    base: base
    joints:
      - {name: j1, gap_mm: 1.0, pouch: {length_mm: 8, width_mm: 9}, axis: {from_mm: [40, 0], to_mm: [40, 36]}}
      - {name: j2, gap_mm: 1.0, pouch: {length_mm: 8, width_mm: 9}, axis: {from_mm: [90, 0], to_mm: [90, 36]}}
"""


def test_a_channel_out_of_its_edge_bond_is_a_shortfall_across_its_link_in_json_and_preview(tmp_path):
    """The routes' shortfalls go the same way: a notch from the far side of link 'mid' leaves the
    channel to j2 0.5 mm short of its edge bond (tests/test_channels.py measures it)."""
    path = tmp_path / "notched.yaml"
    path.write_text(NOTCHED, encoding="utf-8")
    picture = tmp_path / "notched.svg"
    result = _check(path, "--json", "--preview", str(picture))
    assert result.exit_code == 2
    (shortfall,) = json.loads(result.stdout)["shortfalls"]
    assert [shortfall[k] for k in ("kind", "joint", "links", "direction")] == ["channel", "j2", ["mid"], "across"]
    assert shortfall["missing_mm"] == 0.5 and shortfall["fixes"] == []
    assert "make the link 0.50 mm wider there" in result.stderr
    groups = _svg_groups(picture)
    assert len(list(groups["SHORTFALL"].iter(f"{SVG}polygon"))) == 1 and "SHORTFALL_j2" in groups
