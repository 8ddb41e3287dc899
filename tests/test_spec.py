"""The design spec: YAML -> validated, immutable design, its derived views, hash and locations."""

from __future__ import annotations

import copy

import pytest
import yaml
from pydantic import ValidationError

from conftest import DESIGNS, SHIPPED
from design_examples import chain_data
from laminate.design.errors import DesignError
from laminate.design.spec import ALIGNMENT_HOLE_DIAMETER_MM, MaterialPatch, design_from_data, load_design, merge_materials
from laminate.design.stack import BUILTIN_MATERIALS, PRESETS, Process
from laminate.design.yamlio import format_loc, line_of, load_yaml


def raw(name: str) -> dict:
    return yaml.safe_load((DESIGNS / f"{name}.yaml").read_text())


def line_containing(text: str, needle: str, occurrence: int = 1) -> int:
    """1-based line of the ``occurrence``-th line containing ``needle``."""
    hits = [i for i, line in enumerate(text.splitlines(), start=1) if needle in line]
    return hits[occurrence - 1]


# --- the shipped designs ---------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_design_reads_as_written(name):
    data = raw(name)
    design = load_design(DESIGNS / f"{name}.yaml")
    chain = data["linkage"]["chain"]
    assert design.name == name
    assert design.base_link == chain["base"]["name"]
    assert design.link_names == [chain["base"]["name"]] + [link["name"] for link in chain["links"]]
    assert [j.name for j in design.joints] == [link["joint"]["name"] for link in chain["links"]]
    for joint, link in zip(design.joints, chain["links"], strict=True):
        assert joint.gap_mm == link["joint"]["gap_mm"]
        assert joint.pouch.length_mm == link["joint"]["pouch"]["length_mm"]
        assert joint.pouch.width_mm == link["joint"]["pouch"]["width_mm"]
    assert design.layers == PRESETS["thesis"]
    assert design.fixtures.alignment_hole_diameter_mm == ALIGNMENT_HOLE_DIAMETER_MM
    assert design.source_file == str(DESIGNS / f"{name}.yaml")


def test_thesis_stack_and_table_1_laser_settings():
    """Layers top to bottom TPU / adhesive / FR4 / adhesive / TPU with Table 1's settings."""
    design = load_design(DESIGNS / "single_joint.yaml")
    assert [layer.role for layer in design.layers] == ["pouch", "adhesive", "rigid", "adhesive", "pouch"]
    table_1: dict[tuple[str, Process], tuple[int, int, int]] = {
        ("fr4", "cut"): (40, 5, 1000),
        ("silicone_adhesive", "cut"): (50, 60, 1000),
        ("tpu", "cut_bond"): (80, 100, 500),
        ("tpu", "bond"): (60, 80, 500),
    }
    for (material, process), (power, speed, ppi) in table_1.items():
        setting = design.material_library[material].laser[process]
        assert (setting.power_pct, setting.speed_pct, setting.ppi) == (power, speed, ppi)
    fr4 = next(layer for layer in design.layers if layer.role == "rigid")
    assert fr4.thickness_mm == pytest.approx(0.254)  # 0.01 in
    assert design.material_of(fr4).laser["cut"].power_pct == 40


def test_identified_values_are_kept():
    joint = load_design(DESIGNS / "single_joint.yaml").joints[0]
    given = raw("single_joint")["linkage"]["chain"]["links"][0]["joint"]["identified"]
    assert joint.identified is not None
    assert joint.identified.model_dump(exclude_none=True) == given


# --- immutability, defaults, derived views ---------------------------------------------------


def test_design_is_immutable():
    design = load_design(DESIGNS / "single_joint.yaml")
    with pytest.raises(ValidationError):
        design.name = "other"  # type: ignore[misc]
    with pytest.raises(ValidationError):
        design.joints[0].gap_mm = 3.0  # type: ignore[misc]


def test_stack_shorthand_and_default_are_the_thesis_preset():
    base = chain_data(1)
    hashes = set()
    for stack in (None, "thesis", {"preset": "thesis"}):
        data = copy.deepcopy(base)
        if stack is not None:
            data["stack"] = stack
        design = design_from_data(data)
        assert design.layers == PRESETS["thesis"]
        hashes.add(design.content_hash)
    assert len(hashes) == 1


def test_sensor_defaults_and_per_joint_override():
    data = chain_data(2)
    data["sensor"] = {"width_mm": 8.0, "faces": ["top"]}
    data["linkage"]["chain"]["links"][1]["joint"]["sensor"] = {"length_mm": 6.0}
    design = design_from_data(data)
    first, second = design.joints
    assert design.sensor_of(first).width_mm == 8.0 and design.sensor_of(first).faces == ("top",)
    assert design.sensor_of(second).length_mm == 6.0


def test_material_patch_merges_over_the_builtins():
    library = merge_materials({})
    assert library == BUILTIN_MATERIALS
    patch = MaterialPatch.model_validate({"kerf_mm": 0.2, "laser": {"cut": {"power_pct": 45, "speed_pct": 5, "ppi": 1000}}})
    patched = merge_materials({"fr4": patch})
    assert patched["fr4"].kerf_mm == 0.2
    assert patched["fr4"].laser["cut"].power_pct == 45
    assert patched["fr4"].laser["mark"] == BUILTIN_MATERIALS["fr4"].laser["mark"]  # untouched process
    assert patched["fr4"].density_kg_m3 == BUILTIN_MATERIALS["fr4"].density_kg_m3
    assert BUILTIN_MATERIALS["fr4"].kerf_mm != 0.2  # the built-in library itself is unchanged


def test_a_new_material_needs_every_required_field():
    data = chain_data(1, materials={"kapton": {"density_kg_m3": 1420}})
    with pytest.raises(DesignError) as err:
        design_from_data(data)
    (problem,) = err.value.problems
    assert problem.field == "materials"
    assert "kapton" in problem.message and "laser" in problem.message


# --- content hash ----------------------------------------------------------------------------


def test_content_hash_ignores_comments_and_key_order_but_not_values(tmp_path):
    text = (DESIGNS / "manipulator_3dof.yaml").read_text()
    data = yaml.safe_load(text)
    original = load_design(DESIGNS / "manipulator_3dof.yaml").content_hash
    assert len(original) == 64 and int(original, 16) >= 0

    reordered = dict(reversed(list(data.items())))
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(reordered, sort_keys=False))  # no comments, other order
    assert load_design(plain).content_hash == original

    changed = copy.deepcopy(data)
    changed["linkage"]["chain"]["links"][1]["joint"]["gap_mm"] = 1.1
    assert design_from_data(changed).content_hash != original
    # a default written out is the same design
    explicit = copy.deepcopy(data)
    explicit["rated_pressure_kpa"] = load_design(DESIGNS / "manipulator_3dof.yaml").rated_pressure_kpa
    assert design_from_data(explicit).content_hash == original


# --- errors and their locations --------------------------------------------------------------


def test_every_problem_is_reported_with_its_field_and_line(tmp_path):
    text = (DESIGNS / "manipulator_3dof.yaml").read_text()
    text = text.replace("gap_mm: 1.0", "gap_mm: -1.0", 1).replace("length_mm: 40", "length_mm: 0", 1)
    path = tmp_path / "two.yaml"
    path.write_text(text)
    with pytest.raises(DesignError) as err:
        load_design(path)
    by_field = {p.field: p for p in err.value.problems}
    assert set(by_field) == {"linkage.chain.links[0].joint.gap_mm", "linkage.chain.links[1].length_mm"}
    assert by_field["linkage.chain.links[0].joint.gap_mm"].line == line_containing(text, "gap_mm: -1.0")
    assert by_field["linkage.chain.links[1].length_mm"].line == line_containing(text, "length_mm: 0")
    rendered = err.value.render()
    assert rendered.count(str(path)) == 2


def test_design_error_is_located_at_the_joint_it_names():
    path = DESIGNS / "manipulator_3dof.yaml"
    text = path.read_text()
    design = load_design(path)
    error = design.error("something about j2", design.joint_field("j2"))
    (problem,) = error.problems
    assert problem.field == "linkage.chain.links[1].joint"
    assert problem.line == line_containing(text, "joint:", occurrence=2)
    assert error.render().startswith(f"{path}:{problem.line}: linkage.chain.links[1].joint: ")
    with pytest.raises(KeyError):
        design.joint_field("nope")


def test_cross_checks_name_their_fields():
    data = chain_data(3)
    data["linkage"]["chain"]["links"][2]["joint"]["name"] = "j1"
    data["linkage"]["chain"]["links"][1]["name"] = "base"
    data["end_effector"] = {"link": "nowhere", "at_mm": [0, 0]}
    with pytest.raises(DesignError) as err:
        design_from_data(data)
    fields = {p.field: p.message for p in err.value.problems}
    assert "duplicate joint name 'j1'" in fields["linkage.chain.links[2].joint.name"]
    assert "duplicate link name 'base'" in fields["linkage.chain.links[1].name"]
    assert "nowhere" in fields["end_effector.link"]
    assert not any(m.startswith("Value error") for m in fields.values())


@pytest.mark.parametrize(
    "linkage, field",
    [({}, "linkage"), ("both", "linkage")],
    ids=["neither", "both"],
)
def test_exactly_one_linkage_form(linkage, field, outline_data):
    data = chain_data(1)
    if linkage == "both":
        data["linkage"]["outline"] = outline_data("oblique")["linkage"]["outline"]
    else:
        data["linkage"] = linkage
    with pytest.raises(DesignError) as err:
        design_from_data(data)
    assert any(p.field == field and "exactly one" in p.message for p in err.value.problems)


def test_submodel_checks_are_located():
    data = raw("single_joint")
    identified = data["linkage"]["chain"]["links"][0]["joint"]["identified"]
    identified["theta_min_deg"], identified["theta_max_deg"] = 30, 10
    with pytest.raises(DesignError) as err:
        design_from_data(data)
    (problem,) = err.value.problems
    assert problem.field == "linkage.chain.links[0].joint.identified"
    assert "theta_min_deg" in problem.message


def test_unsafe_yaml_tags_are_refused(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "evil.yaml"
    path.write_text(f'name: !!python/object/apply:os.system ["touch {marker}"]\n')
    with pytest.raises(DesignError) as err:
        load_design(path)
    assert "malformed YAML" in err.value.render()
    assert err.value.problems[0].line == 1
    assert not marker.exists()


def test_yaml_lines_and_field_paths(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("a:\n  b:\n    - x: 1\n    - x: 2\n      y: 3\n")
    data, lines = load_yaml(path)
    assert data == {"a": {"b": [{"x": 1}, {"x": 2, "y": 3}]}}
    assert lines[("a",)] == 1 and lines[("a", "b")] == 2
    assert lines[("a", "b", 1, "x")] == 4 and lines[("a", "b", 1, "y")] == 5
    # an unknown tail falls back to the deepest known prefix
    assert line_of(lines, ("a", "b", 1, "z")) == 4
    assert format_loc(("linkage", "chain", "links", 1, "joint")) == "linkage.chain.links[1].joint"
    assert format_loc(()) == ""
