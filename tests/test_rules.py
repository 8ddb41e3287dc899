"""Design-rule check: the shipped designs pass; a deliberately bad design for each rule fails that
rule and only that rule; ``laminate check`` reports every rule and ``laminate build`` refuses
to write cut files unless told to, then marks the violations."""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
import yaml
from shapely import affinity
from typer.testing import CliRunner

from invariants import lines_of
from laminate.app.cli import app
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.lanes.lanes import plan_lanes
from laminate.layout.layers.assemble import build_layers
from laminate.layout.layers.paths import Circle, Laminate, face_of_layer
from laminate.layout.linkage.links import build_linkage
from laminate.layout.regions.joint_regions import build_regions
from laminate.layout.routes.channels import route_channels
from laminate.rules import RULES, narrowest_widths, run_rules

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


def _single() -> dict[str, Any]:
    return yaml.safe_load((DESIGNS / "single_joint.yaml").read_text())


def _joint(data: dict[str, Any]) -> dict[str, Any]:
    return data["linkage"]["chain"]["links"][0]["joint"]


def _notched() -> dict[str, Any]:
    """A two-link outline whose driven link is notched from one edge to leave a 0.3 mm web."""
    return {
        "name": "notched",
        "linkage": {"outline": {
            "points_mm": [[0, 0], [80, 0], [80, 35.7], [82, 35.7], [82, 0], [90, 0], [90, 36], [0, 36]],
            "links": [{"name": "base", "at_mm": [10, 18]}, {"name": "arm", "at_mm": [70, 18]}],
            "base": "base",
            "joints": [{"name": "hinge", "gap_mm": 1.2, "pouch": {"length_mm": 8, "width_mm": 9},
                        "axis": {"from_mm": [45, 0], "to_mm": [45, 36]}}],
        }},
    }


def _edit(change: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
    data = _single()
    change(data)
    return data


def _three() -> dict[str, Any]:
    return yaml.safe_load((DESIGNS / "manipulator_3dof.yaml").read_text())


def _edit_three(change: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
    data = _three()
    change(data)
    return data


# Designs the spec can express: each breaks one rule by a clear margin (channel sizes the router
# would lay against the films' rules are refused up front: REFUSED_SIZES below). The weld-aware rules
# (min_bond, min_channel_width, channel_clearance, release_clearance, seal_lines) count every
# drawn bond line as the centre of a 0.5 mm weld (the TPU settings' bond_width_mm).
BAD_DESIGNS: dict[str, dict[str, Any]] = {
    "min_cut_feature": _edit(lambda d: _joint(d).update(gap_mm=0.2)),  # a 0.2 mm gap, 0.3 needed
    "min_web": _notched(),  # 0.3 mm of material left where 0.5 is needed
    # pouch seal line 0.7 mm from its window's cut-and-bond: 0.2 mm of clear film, 0.3 needed
    "min_bond": _edit(lambda d: (_joint(d)["pouch"].update(seal_margin_mm=0.5), d.update(sensor={"spacing_mm": 0.7}))),
    # a second seal line 0.6 mm from the first: 0.1 mm of film between the two welds
    "seal_lines": _edit(lambda d: _joint(d)["pouch"].update(seal_lines=2, seal_line_spacing_mm=0.6)),
    "hole_edge_clearance": _edit(lambda d: d.update(fixtures={"frame_margin_mm": 3.4})),
    "sensor_in_joint": _edit(lambda d: d.update(sensor={"length_mm": 3.0})),  # 0.75 mm on each link
    "bridges": _edit(lambda d: d.update(fixtures={"bridge_width_mm": 0.3})),
    # mouths drawn 2 mm open for a 1.6 mm tube, which laid flat needs pi 1.6 / 2 + 0.5 = 3.01 mm
    "mouth_width": _edit(lambda d: d.update(ports={"mouth_width_mm": 2.0})),
    # 3 mm tubes at a 7 mm pitch: top and bottom mouths 3.5 mm apart, 3 + 1 mm needed (the mouths
    # drawn at the least width the mouth_width rule takes, 5.25 mm, so that they fit the pitch)
    "port_separation": _edit(lambda d: d.update(ports={"tube_od_mm": 3.0, "pitch_mm": 7.0, "mouth_width_mm": 5.25})),
    # a 3 mm barb hole in a pad 0.3 mm beyond the 3 mm flange: 0.05 mm of film to the weld, 0.6 needed
    "barb_land": _edit(lambda d: d.update(ports={"style": "barb", "barb_od_mm": 3.0, "barb_flange_mm": 3.0,
                                                 "pad_margin_mm": 0.3})),
}
# Rules that only measure one port style: the other style reports nothing to measure.
STYLE_RULES = {"mouth_width": "edge", "barb_land": "barb"}


def _shipped() -> Laminate:
    return build_laminate(design_from_data(_single()))


# Rules the geometry builder always satisfies: break the built geometry itself.
def _pouch_off_its_links() -> Laminate:
    lam = _shipped()
    name, layout = next(iter(lam.layouts.items()))
    moved = affinity.translate(layout.pouch_footprint, xoff=40.0)  # past the far end of the arm
    return dataclasses.replace(lam, layouts={name: dataclasses.replace(layout, pouch_footprint=moved)})


def _glued_pouch() -> Laminate:
    lam = _shipped()
    adhesive = next(layer.name for layer in lam.layers if layer.role == "adhesive")
    glued = shapely.union_all([lam.material[adhesive], *(layout.pouch_interior for layout in lam.layouts.values())])
    return dataclasses.replace(lam, material={**lam.material, adhesive: glued})


def _glued_round_the_tubes() -> Laminate:
    """Adhesive left under every tube zone, as the layers were before the zones were cut."""
    lam = _shipped()
    zones = shapely.union_all([c.tube_zone for c in lam.channels]).intersection(lam.linkage.outline)
    glued = {layer.name: shapely.union_all([lam.material[layer.name], zones]) for layer in lam.layers if layer.role == "adhesive"}
    return dataclasses.replace(lam, material={**lam.material, **glued})


def _symmetric_holes() -> Laminate:
    lam = _shipped()
    minx, miny, maxx, maxy = lam.sheet.bounds
    r = lam.holes[0].radius_mm
    inset = lam.design.fixtures.frame_margin_mm / 2
    corners = [(minx + inset, miny + inset), (maxx - inset, miny + inset), (minx + inset, maxy - inset),
               (maxx - inset, maxy - inset)]
    return dataclasses.replace(lam, holes=tuple(Circle(c, r) for c in corners))


def _pouch_without_channel() -> Laminate:
    lam = build_laminate(design_from_data(yaml.safe_load((DESIGNS / "manipulator_3dof.yaml").read_text())))
    return dataclasses.replace(lam, channels=lam.channels[1:])


def _routed_without_size_check(data: dict[str, Any]) -> Laminate:
    """The layers the router lays for channel sizes that build_laminate refuses up front
    (laminate.channels.check_channel_sizes): the stages run one by one without that check."""
    design = design_from_data(copy.deepcopy(data))
    return build_layers(route_channels(plan_lanes(build_regions(design, build_linkage(design)))))


# Channel sizes refused before routing: what the router would lay with them.
REFUSED_SIZES: dict[str, dict[str, Any]] = {
    # 0.9 mm drawn (above the 0.5 mm limit) less a 0.5 mm weld: a 0.4 mm passage
    "min_channel_width": _edit(lambda d: d.update(channels={"width_mm": 0.9})),
    # neighbouring channel walls 0.7 mm apart: 0.2 mm of clear film; the edge limit relaxed so
    # the same 0.7 mm to the part edge does not trip release_clearance as well, and the adhesive's
    # web, which the last mouth's tube zone leaves 0.7 mm less half a weld from the part edge
    "channel_clearance": _edit_three(lambda d: d.update(
        channels={"min_bond_mm": 0.7},
        materials={"tpu": {"rules": {"release_clearance_mm": 0.1}}, "silicone_adhesive": {"rules": {"min_web_mm": 0.4}}},
    )),
    # the channel 0.85 mm from the part edge: 0.35 mm of film between its weld and the release melt
    "release_clearance": _edit(lambda d: d.update(channels={"min_bond_mm": 0.85})),
}


BAD_LAMINATES: dict[str, Callable[[], Laminate]] = {
    **{rule: functools.partial(_routed_without_size_check, data) for rule, data in REFUSED_SIZES.items()},
    "pouch_within_link": _pouch_off_its_links,
    "adhesive_clear_of_pouches": _glued_pouch,
    "plies_free_at_ports": _glued_round_the_tubes,
    "alignment_asymmetry": _symmetric_holes,
    "channels_connected": _pouch_without_channel,
}


def test_every_rule_has_a_bad_case():
    assert set(BAD_DESIGNS) | set(BAD_LAMINATES) == set(RULES)


@pytest.mark.parametrize("style", ["edge", "barb"])
@pytest.mark.parametrize("name", ["single_joint", "manipulator_3dof"])
def test_shipped_designs_pass_every_rule(name, style):
    data = yaml.safe_load((DESIGNS / f"{name}.yaml").read_text())
    data["ports"] = {**data.get("ports", {}), "style": style}
    results = run_rules(build_laminate(design_from_data(data)))
    assert [r.rule for r in results] == list(RULES)
    assert [r.rule for r in results if r.status == "fail"] == []
    for r in results:
        if STYLE_RULES.get(r.rule, style) != style:
            assert r.value is None and r.status == "pass", r
            continue
        assert r.value is not None and r.limit is not None and r.where, r


@pytest.mark.parametrize("rule", sorted(BAD_DESIGNS))
def test_a_bad_design_fails_its_rule_and_only_that_rule(rule):
    results = run_rules(build_laminate(design_from_data(copy.deepcopy(BAD_DESIGNS[rule]))))
    failed = [r for r in results if r.status == "fail"]
    assert [r.rule for r in failed] == [rule], [(r.rule, r.value, r.limit, r.where) for r in failed]
    (result,) = failed
    assert result.value is not None and result.limit is not None
    assert result.value < result.limit
    assert result.markers, "a failure is marked for the preview"


@pytest.mark.parametrize("rule", sorted(BAD_LAMINATES))
def test_bad_geometry_fails_its_rule_and_only_that_rule(rule):
    results = run_rules(BAD_LAMINATES[rule]())
    failed = [r for r in results if r.status == "fail"]
    assert [r.rule for r in failed] == [rule], [(r.rule, r.value, r.limit, r.where) for r in failed]


def test_measured_values_are_the_designs_own_dimensions():
    by_rule = {r.rule: r for r in run_rules(_shipped())}
    design = design_from_data(_single())
    joint = _joint(_single())
    weld = design.material_library["tpu"].weld_width_mm("bond")
    assert by_rule["min_cut_feature"].value == pytest.approx(min(joint["gap_mm"], design.fixtures.moat_mm), abs=1e-3)
    # the passage is the drawn width less one weld; the release clearance the edge bond less
    # half a weld and half the release melt
    assert by_rule["min_channel_width"].value == pytest.approx(design.channels.width_mm - weld, abs=1e-3)
    assert by_rule["release_clearance"].value == pytest.approx(design.channels.min_bond_mm - weld, abs=1e-6)
    assert design.linkage.chain is not None
    # the seal weld lies outside the interior (its path half a weld out): a whole weld of the margin is taken
    assert by_rule["seal_lines"].value == pytest.approx(design.linkage.chain.links[0].joint.pouch.seal_margin_mm - weld)
    # the hole sits at half the frame margin from the sheet edge
    radius = design.fixtures.alignment_hole_diameter_mm / 2
    assert by_rule["hole_edge_clearance"].value == pytest.approx(design.fixtures.frame_margin_mm / 2 - radius)
    three = {r.rule: r for r in run_rules(build_laminate(design_from_data(_three())))}
    assert three["channel_clearance"].value == pytest.approx(design.channels.min_bond_mm - weld, abs=1e-6)
    bad = {r.rule: r for r in run_rules(build_laminate(design_from_data(copy.deepcopy(BAD_DESIGNS["min_web"]))))}
    assert bad["min_web"].value == pytest.approx(0.3, abs=1e-3)
    assert "link 'arm'" in bad["min_web"].where


@pytest.mark.parametrize("weld_mm", [0.3, 0.45, 0.6])
def test_weld_aware_rules_move_with_the_weld_width(weld_mm):
    """Each weld-aware value is its centre-line distance less the welds: setting bond_width_mm on
    the films' settings moves it by exactly that."""
    data = _three()
    tpu = design_from_data(_three()).material_library["tpu"]
    laser = {p: {**tpu.laser[p].model_dump(), "bond_width_mm": weld_mm} for p in ("bond", "cut_bond")}
    data["materials"] = {"tpu": {"laser": laser}}
    design = design_from_data(data)
    by_rule = {r.rule: r for r in run_rules(build_laminate(design))}
    assert by_rule["min_channel_width"].value == pytest.approx(design.channels.width_mm - weld_mm, abs=1e-3)
    assert by_rule["channel_clearance"].value == pytest.approx(design.channels.min_bond_mm - weld_mm, abs=1e-6)
    # the release melt is the cut-and-bond weld the film cut is made from
    assert by_rule["release_clearance"].value == pytest.approx(design.channels.min_bond_mm - weld_mm, abs=1e-6)
    assert "less" in by_rule["min_channel_width"].where and f"{weld_mm:g} mm weld" in by_rule["min_channel_width"].where


def test_a_double_seal_is_two_lines_with_a_closed_pocket_and_passes():
    data = _edit_three(lambda d: [link["joint"]["pouch"].update(seal_lines=2) for link in d["linkage"]["chain"]["links"]])
    lam = build_laminate(design_from_data(data))
    assert [r.rule for r in run_rules(lam) if r.status == "fail"] == []
    for layer in (s.name for s in lam.layers if s.role == "pouch"):
        seals = [p for p in lam.paths_of(layer, "bond") if p.kind == "seal"]
        assert sorted({p.owner for p in seals}) == sorted(lam.layouts)
        for joint, layout in lam.layouts.items():
            lines = shapely.union_all(lines_of(p for p in seals if p.owner == joint))
            spacing = layout.joint.spec.pouch.seal_line_spacing_mm
            face = face_of_layer(lam.design, layer)
            # centre to centre from the first seal path, which runs half a weld outside the interior
            assert lines.distance(layout.pouch_bonds[face].exterior) == pytest.approx(spacing, abs=1e-6)
            assert layout.pouch_footprint.covers(lines)
            # the second line ends on its own channel's welds: the band between the lines is closed
            channel = next(c for c in lam.channels_on(face) if c.joint == joint)
            system = shapely.union_all([layout.pouch_bonds[face], channel.polygon, channel.port])
            assert isinstance(system, shapely.Polygon)
            for line in getattr(lines, "geoms", [lines]):
                for end in (line.coords[0], line.coords[-1]):
                    assert system.exterior.distance(shapely.Point(end)) < 1e-6


def test_an_edge_ports_own_mouth_is_exempt_from_the_release_clearance():
    """The channels' mouths run out across the part edge (the release cut opens them) and pass
    release_clearance; the same mouth drawn as part of the channel, its port moved inside, fails it."""
    lam = _shipped()
    assert lam.design.ports.style == "edge"
    results = {r.rule: r for r in run_rules(lam)}
    assert results["release_clearance"].status != "fail", results["release_clearance"]
    channel = lam.channels[0]
    assert channel.port.crosses(lam.linkage.outline.exterior)
    inside = channel.port.intersection(lam.linkage.outline.buffer(-2.0))
    merged = shapely.union_all([channel.polygon, channel.port])
    assert isinstance(merged, shapely.Polygon) and isinstance(inside, shapely.Polygon)
    as_channel = dataclasses.replace(channel, polygon=merged, port=inside)
    results = {r.rule: r for r in run_rules(dataclasses.replace(lam, channels=(as_channel, *lam.channels[1:])))}
    assert results["release_clearance"].status == "fail"
    value = results["release_clearance"].value
    assert value is not None and value < 0


def test_narrowest_width_of_known_shapes():
    strip = shapely.box(0, 0, 20, 1.5)
    dumbbell = shapely.union_all([shapely.box(0, 0, 5, 5), shapely.box(5, 2, 10, 2.7), shapely.box(10, 0, 15, 5)])
    widths = narrowest_widths([strip, dumbbell], cap=4.0)
    assert widths == pytest.approx([1.5, 0.7], abs=1e-3)


# --- command line ---------------------------------------------------------------------------


def _write(tmp_path: Path, data: dict[str, Any], name: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_check_prints_every_rule_and_exits_2_on_a_failure(tmp_path):
    runner = CliRunner()
    good = runner.invoke(app, ["check", str(DESIGNS / "single_joint.yaml"), "--json"])
    assert good.exit_code == 0, good.output
    report = json.loads(good.stdout)
    assert report["ok"] is True
    assert [r["rule"] for r in report["rules"]] == list(RULES)
    for r in report["rules"]:
        assert set(r) == {"rule", "status", "value", "limit", "where", "message"}
        assert r["status"] in ("pass", "warn")
    bad_file = _write(tmp_path, BAD_DESIGNS["min_cut_feature"], "thin_gap")
    bad = runner.invoke(app, ["check", str(bad_file), "--json"])
    assert bad.exit_code == 2
    report = json.loads(bad.stdout)
    assert report["ok"] is False
    failed = [r for r in report["rules"] if r["status"] == "fail"]
    assert [r["rule"] for r in failed] == ["min_cut_feature"]
    assert failed[0]["value"] == pytest.approx(0.2, abs=1e-3) and failed[0]["limit"] == pytest.approx(0.3)
    assert "fr4" in failed[0]["where"] or "adhesive" in failed[0]["where"]
    table = runner.invoke(app, ["check", str(bad_file)])
    assert table.exit_code == 2
    for rule in RULES:
        assert rule[:12] in table.output
    assert "fail" in table.output and "min_cut_feature" in table.output


def test_build_refuses_a_failing_design_and_writes_nothing(tmp_path):
    bad_file = _write(tmp_path, BAD_DESIGNS["min_bond"], "tight")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["build", str(bad_file), "-o", str(out)])
    assert result.exit_code == 2
    assert "min_bond" in result.output and "nothing written" in result.output
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_build_with_allow_drc_errors_marks_violations_on_a_drc_layer(tmp_path):
    bad_file = _write(tmp_path, BAD_DESIGNS["min_bond"], "tight")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["build", str(bad_file), "-o", str(out), "--allow-drc-errors"])
    assert result.exit_code == 0, result.output
    assert (out / "cut" / "01_pouch_top.dxf").is_file()
    svg = (out / "preview.svg").read_text()
    assert 'id="DRC"' in svg and 'id="DRC_min_bond"' in svg and ">min_bond<" in svg
    good = tmp_path / "good"
    assert CliRunner().invoke(app, ["build", str(DESIGNS / "single_joint.yaml"), "-o", str(good)]).exit_code == 0
    assert 'id="DRC"' not in (good / "preview.svg").read_text()
    # the PNG shows the same marks: magenta over white where the violations are, none on a good design
    def magenta(folder):
        from PIL import Image

        rgb = np.asarray(Image.open(folder / "preview.png").convert("RGB")).astype(int)
        return int(((rgb[..., 0] >= 245) & (rgb[..., 2] >= 245) & (rgb[..., 1] <= 160)).sum())

    assert magenta(out) > 20 and magenta(good) == 0


def test_a_design_can_relax_a_materials_limit():
    """The limits are the stack's per-material values: a design that measured its film overrides one
    (and the channel sizes refused under the default limits are then laid)."""
    data = copy.deepcopy(REFUSED_SIZES["channel_clearance"])
    data["materials"]["tpu"]["rules"]["min_bond_land_mm"] = 0.15
    design = design_from_data(data)
    tpu = design.material_library["tpu"]
    assert tpu.rules.min_bond_land_mm == 0.15
    assert tpu.rules.min_web_mm == design_from_data(_single()).material_library["tpu"].rules.min_web_mm
    results = {r.rule: r for r in run_rules(build_laminate(design))}
    assert results["channel_clearance"].status in ("pass", "warn")
    assert results["channel_clearance"].limit == pytest.approx(0.15)


@pytest.mark.parametrize("key", ["chain_1", "chain_3", "chain_8", "outline_oblique", "outline_three"])
def test_generated_and_outline_designs_pass(key):
    from conftest import laminate_for

    failed = [(r.rule, r.value, r.limit, r.where) for r in run_rules(laminate_for(key)) if r.status == "fail"]
    assert failed == []
