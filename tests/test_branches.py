"""``branches:`` in the chain form: sub-chains leaving a link's side, mirrored and repeated, laid
out as the outline form; errors name the chain's own field and line; generated branched trees
lay out with every rule passing or fail with a located error."""

from __future__ import annotations

import math
import random
from pathlib import Path
from typing import Any

import pytest
import shapely
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely import affinity

from laminate.design.branches import MIN_AXIS_TO_LINK_DEG
from laminate.design.errors import DesignError
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate
from laminate.layout.linkage.inputs import MIN_AXIS_TO_LINK_DEG as CHAIN_MIN_AXIS_DEG
from laminate.rules import run_rules

POUCH = {"length_mm": 8, "width_mm": 9}


def finger(prefix: str, widths: tuple[float, ...] = (30, 30), lengths: tuple[float, ...] = (34, 28)) -> list[dict[str, Any]]:
    return [{"name": f"{prefix}{i + 1}", "length_mm": length, "width_mm": width,
             "joint": {"name": f"{prefix}j{i + 1}", "gap_mm": 1.0, "pouch": POUCH}}
            for i, (width, length) in enumerate(zip(widths, lengths, strict=True))]


def design_data(branches: list[dict[str, Any]], hub: tuple[float, float] = (70, 40), links: list | None = None) -> dict:
    chain: dict[str, Any] = {"base": {"name": "palm", "length_mm": hub[0], "width_mm": hub[1]}, "branches": branches}
    if links:
        chain["links"] = links
    return {"name": "branched", "linkage": {"chain": chain}}


def write(tmp_path: Path, data: dict[str, Any]) -> Path:
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def branch(**fields: Any) -> dict[str, Any]:
    return {"parent": "palm", "side": "left", "at_mm": 40, "stem_mm": 9, "width_mm": 30, "links": finger("f"), **fields}


def test_the_branch_rule_is_the_chains():
    assert MIN_AXIS_TO_LINK_DEG == CHAIN_MIN_AXIS_DEG


def test_a_mirrored_branch_is_the_reflection_across_its_parents_centre_line(tmp_path):
    laminate = build_laminate(load_design(write(tmp_path, design_data([branch(mirror=True, heading_deg=-12)]))))
    linkage = laminate.linkage
    outline = linkage.outline
    mirror = affinity.scale(outline, 1.0, -1.0, origin=(0, 0))
    assert outline.symmetric_difference(mirror).area < 1e-6
    for name in ("fj1", "fj2"):
        a, b = linkage.joint(name), linkage.joint(name + "_m")
        assert b.origin == pytest.approx((a.origin[0], -a.origin[1]), abs=1e-6)
        assert b.chord_length_mm == pytest.approx(a.chord_length_mm, abs=1e-6)
    assert linkage.link("f1_m").polygon.area == pytest.approx(linkage.link("f1").polygon.area, rel=1e-9)
    # the left branch leaves toward +y, leaning back 12 degrees from square
    j1 = linkage.joint("fj1")
    assert math.degrees(math.atan2(j1.normal[1], j1.normal[0])) == pytest.approx(90 - 12, abs=1e-6)


def test_repeated_copies_stand_pitch_apart_along_the_parent(tmp_path):
    data = design_data([branch(side="right", at_mm=25, repeat=3, pitch_mm=45, links=finger("f")[:1])], hub=(150, 40))
    linkage = build_laminate(load_design(write(tmp_path, data))).linkage
    origins = [linkage.joint(name).origin for name in ("fj1", "fj1_2", "fj1_3")]
    assert [o[0] for o in origins] == pytest.approx([25, 70, 115], abs=1e-6)
    assert {round(o[1], 6) for o in origins} == {-(20 + 9)}
    assert {linkage.joint(n).parent for n in ("fj1", "fj1_2", "fj1_3")} == {"palm"}


def test_a_branch_on_a_branch_and_on_a_chain_link(tmp_path):
    links = finger("c", widths=(36,), lengths=(60,))
    data = design_data([branch(parent="c1", at_mm=30, links=finger("s", (30,), (40,)))], links=links)
    linkage = build_laminate(load_design(write(tmp_path, data))).linkage
    assert linkage.joint("sj1").parent == "c1"
    assert linkage.link("s1").depth == 2


def errors_of(tmp_path: Path, data: dict[str, Any]) -> list[str]:
    path = write(tmp_path, data)
    with pytest.raises(DesignError) as caught:
        build_laminate(load_design(path))
    return [p.render(str(path)) for p in caught.value.problems]


def line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def test_unknown_parent_names_the_field_and_line(tmp_path):
    errors = errors_of(tmp_path, design_data([branch(parent="plam")]))
    line = line_of(tmp_path / "d.yaml", "parent: plam")
    assert errors == [f"{tmp_path / 'd.yaml'}:{line}: linkage.chain.branches[0].parent: branch parent 'plam' is not a link "
                      "of the chain or of an earlier branch; known: palm"]


def test_a_branch_beyond_its_parents_side_is_refused_at_at_mm(tmp_path):
    [error] = errors_of(tmp_path, design_data([branch(at_mm=60)]))
    line = line_of(tmp_path / "d.yaml", "at_mm: 60")
    assert f":{line}: linkage.chain.branches[0].at_mm: branch leaving 'palm' at 60 mm" in error
    assert "takes 45.00 to 75.00 mm along its left side, which is free from 0.00 to 70.00 mm" in error


def test_branches_leaning_into_each_other_are_refused(tmp_path):
    errors = errors_of(tmp_path, design_data([branch(at_mm=20, heading_deg=-30, stem_mm=20),
                                              branch(at_mm=62, heading_deg=30, stem_mm=20, links=finger("g"))], hub=(85, 40)))
    assert len(errors) == 1
    assert "linkage.chain.branches[1]: a stem on link 'palm' and a stem on link 'palm' overlap by" in errors[0]


def test_a_leaning_branch_needs_a_stem_that_keeps_its_first_gap_off_the_parent(tmp_path):
    [error] = errors_of(tmp_path, design_data([branch(at_mm=50, heading_deg=-30)], hub=(80, 40)))
    assert "linkage.chain.branches[0].stem_mm: joint 'fj1' is" in error and "make stem_mm" in error
    fix = float(error.rsplit("make stem_mm ", 1)[1])
    build_laminate(load_design(write(tmp_path, design_data([branch(at_mm=50, heading_deg=-30, stem_mm=fix)], hub=(80, 40)))))


def test_mirror_names_clashing_are_duplicates_at_the_templates_line(tmp_path):
    data = design_data([branch(mirror=True, mirror_suffix="2"), branch(side="right", at_mm=80, links=finger("f2"),
                                                                      width_mm=26)], hub=(110, 40))
    errors = errors_of(tmp_path, data)
    assert any("duplicate link name 'f22'" in e and "linkage.chain.branches[1].links[1].name" in e for e in errors), errors


def test_branches_whose_stems_overlap_on_their_parent_are_refused(tmp_path):
    # side by side, 20 mm wide, 15 mm apart: 5 mm by the 9 mm stems outside the palm (inside it they may cross)
    [error] = errors_of(tmp_path, design_data([branch(at_mm=25, width_mm=20, links=finger("f", (20, 20))),
                                               branch(at_mm=40, width_mm=20, links=finger("g", (20, 20)))], hub=(80, 40)))
    assert "linkage.chain.branches[1]: a stem on link 'palm' and a stem on link 'palm' overlap by 45.00 mm^2" in error


def test_repeat_needs_a_pitch(tmp_path):
    [error] = errors_of(tmp_path, design_data([branch(repeat=2)]))
    assert "linkage.chain.branches[0].pitch_mm: repeat 2 needs pitch_mm > 0" in error


def test_a_too_narrow_branch_joint_names_its_own_field(tmp_path):
    data = design_data([branch(width_mm=16, links=finger("f", (16, 16)))])
    errors = errors_of(tmp_path, data)
    assert any("linkage.chain.branches[0].links[" in e and "is too narrow" in e for e in errors), errors
    assert all(":" in e.split(": ")[0] for e in errors)  # file:line


def test_a_chain_needs_a_joint(tmp_path):
    data = {"name": "x", "linkage": {"chain": {"base": {"name": "b", "length_mm": 10, "width_mm": 10}}}}
    [error] = errors_of(tmp_path, data)
    assert "linkage.chain.links: a chain needs a joint: give links, branches or both" in error


# --- generated branched trees ------------------------------------------------------------------


def random_branched(rng: random.Random) -> dict[str, Any]:
    """A palm with one to three branch entries along it, each on a random side (or mirrored),
    repeated once or twice, heading -25..25 degrees, of one or two links; generously sized."""
    entries, at, count = [], 25.0 + rng.uniform(0, 10), 0
    for e in range(rng.randint(1, 3)):
        n_links = rng.randint(1, 2)
        repeat = rng.choice((1, 1, 2))
        heading = round(rng.uniform(-25, 25), 2) if rng.random() < 0.6 else 0.0
        width = round(28 + 2.5 * (n_links - 1) + rng.uniform(0, 6), 2)
        foot = width / math.cos(math.radians(heading))
        pitch = round(foot + 20 + rng.uniform(0, 10), 2)
        lengths = tuple(round(rng.uniform(30, 40), 2) for _ in range(n_links))
        entry = {"parent": "palm", "side": rng.choice(("left", "right")), "at_mm": round(at + foot / 2, 2),
                 "heading_deg": heading, "stem_mm": round(rng.uniform(8, 12), 2), "width_mm": width,
                 "mirror": rng.random() < 0.5, "links": finger(f"b{e}", (width,) * n_links, lengths)}
        if repeat > 1:
            entry.update(repeat=repeat, pitch_mm=pitch)
        entries.append(entry)
        at += foot + (repeat - 1) * pitch + 25 + rng.uniform(0, 10)
        count += n_links * repeat * (2 if entry["mirror"] else 1)
    hub_width = max(40.0, 6.0 * count + 16)
    return design_data(entries, hub=(round(at + 10, 2), round(hub_width, 2)))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1))
def test_generated_branched_trees_lay_out_and_pass_every_rule_or_fail_located(seed, tmp_path):
    data = random_branched(random.Random(seed))
    path = write(tmp_path, data)
    try:
        laminate = build_laminate(load_design(path))
    except DesignError as err:
        for problem in err.problems:  # a located one-line error at the chain's own fields
            assert problem.line is not None and problem.field.startswith("linkage.chain"), problem
        return
    names = {j.name for j in laminate.linkage.joints}
    for entry in data["linkage"]["chain"]["branches"]:
        for k in range(entry.get("repeat", 1)):
            suffix = f"_{k + 1}" if k else ""
            for link in entry["links"]:
                assert link["joint"]["name"] + suffix in names
                if entry["mirror"]:
                    assert link["joint"]["name"] + suffix + "_m" in names
    outline = laminate.linkage.outline
    assert outline.is_valid and not list(outline.interiors)
    assert shapely.union_all([link.polygon for link in laminate.linkage.links]).area < outline.area
    failed = [r.as_dict() for r in run_rules(laminate) if r.status != "pass"]
    assert not failed, (seed, failed)


# --- values defined once: YAML anchors --------------------------------------------------------


GRIPPER = Path(__file__).resolve().parents[1] / "designs" / "gripper_2finger.yaml"


def edited(tmp_path: Path, old: str, new: str) -> Path:
    path = tmp_path / "g.yaml"
    text = GRIPPER.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return path


def line_with(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def test_an_anchored_value_that_is_wrong_is_reported_at_its_anchor_for_every_use(tmp_path):
    path = edited(tmp_path, "width_mm: 9}", "width_mm: -9}")
    line = line_with(path, "&pouch")
    with pytest.raises(DesignError) as caught:
        load_design(path)
    field = "linkage.chain.branches[0].links[{}].joint.pouch.width_mm"
    assert [p.render(str(path)) for p in caught.value.problems] == [
        f"{path}:{line}: {field.format(i)}: Input should be greater than 0" for i in (0, 1)]


def test_an_undefined_alias_and_an_overridden_merge_key_keep_their_line(tmp_path):
    path = edited(tmp_path, "pouch: *pouch}", "pouch: *pouh}")
    with pytest.raises(DesignError) as caught:
        load_design(path)
    assert caught.value.render() == f"{path}:{line_with(path, '*pouh')}: malformed YAML: found undefined alias 'pouh'"
    path = edited(tmp_path, "pouch: *pouch}", "pouch: {<<: *pouch, width_mm: -2}}")
    with pytest.raises(DesignError) as caught:
        load_design(path)
    assert caught.value.render() == (f"{path}:{line_with(path, '<<: *pouch')}: linkage.chain.branches[0].links[1].joint.pouch"
                                     ".width_mm: Input should be greater than 0")


def test_identify_write_refuses_a_joint_whose_block_its_mirror_shares(tmp_path):
    from laminate.app.design_edit import write_identified

    path = edited(tmp_path, "name: gripper_2finger", "name: gripper_copy")
    before = path.read_text()
    with pytest.raises(DesignError) as caught:
        write_identified(load_design(path), {"knuckle_m": {"theta_max_deg": 70.0}})
    [problem] = caught.value.problems
    assert problem.field == "linkage.chain.branches[0].links[0].joint" and problem.line == line_with(path, "name: knuckle")
    assert "copy of one branch with 'knuckle'" in problem.message
    assert path.read_text() == before
