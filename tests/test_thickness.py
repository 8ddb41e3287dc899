"""Laser settings that follow thickness, read back from cut_settings.csv/.json and the
fabrication sheet: a layer of Table 1's thickness keeps Table 1 exactly; a 0.4 mm FR4 core (and
the 0.68 mm stack its bridges cut through) gets settings derived by the stated rule, which its
source names; the sheet names the stock by its real thickness, with the catalogue part only when
that part is that thickness; the rule itself on any thickness (hypothesis)."""

from __future__ import annotations

import csv
import json
import math
import random
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import DESIGNS
from export.fabrication import fabrication_text
from export.settings import file_rows, write_settings
from laminate.design.spec import design_from_data, load_design
from laminate.design.stack import (
    BUILTIN_MATERIALS,
    CUT_DEPTH_PER_PASS,
    FR4_THICKNESS_MM,
    MAX_PASSES,
    SETTING_STEP_PCT,
    TABLE_1,
    THESIS_STACK_MM,
    WELD_ENERGY_EXPONENT,
    LaserSetting,
    Process,
    at_thickness,
)
from laminate.layout.build import build_laminate
from random_designs import random_design_data

CORE_0P4 = Path(__file__).parent / "designs" / "core_0p4mm.yaml"
TABLE_1_ROWS = {  # thesis Table 1: (material, process) -> power %, speed %, PPI, read from the thesis
    ("fr4", "cut"): (40.0, 5.0, 1000),
    ("silicone_adhesive", "cut"): (50.0, 60.0, 1000),
    ("tpu", "cut_bond"): (80.0, 100.0, 500),
    ("tpu", "bond"): (60.0, 80.0, 500),
}


def _rows(design_path: Path, folder: Path) -> tuple[list[dict[str, str]], list[dict]]:
    laminate = build_laminate(load_design(design_path))
    write_settings(laminate, folder)
    with open(folder / "cut" / "cut_settings.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    document = json.loads((folder / "cut" / "cut_settings.json").read_text(encoding="utf-8"))
    return rows, document["settings"]


def _row(rows: list[dict[str, str]], file: str, process: str) -> dict[str, str]:
    (row,) = [r for r in rows if r["file"] == file and r["process"] == process]
    return row


def _numbers(row: dict) -> tuple[float, float, int, int]:
    return float(row["power_pct"]), float(row["speed_pct"]), int(row["ppi"]), int(row["passes"])


def test_a_0p4_mm_core_gets_derived_settings_that_name_their_rule(tmp_path):
    rows, settings = _rows(CORE_0P4, tmp_path / "thick")
    thin, _ = _rows(DESIGNS / "single_joint.yaml", tmp_path / "thin")
    for table in (rows, settings):  # the CSV and the JSON say the same
        core = _row(table, "03_fr4.dxf", "cut")
        # 0.4 / 0.254 = 1.57 reference thicknesses: two passes of Table 1's FR4 cut
        assert _numbers(core) == (40.0, 5.0, 1000, 2)
        assert _numbers(core) != _numbers(_row(thin, "03_fr4.dxf", "cut"))
        assert core["source"].startswith("derived from thesis Table 1")
        for words in ("0.254 mm", "for 0.4 mm", "passes × 0.4/0.254 rounded up", "calibrate on the coupon"):
            assert words in core["source"], words
        # the bridges: the whole 0.68 mm stack, from the two passes made for the thesis's 0.534 mm
        bridge = _row(table, "release.dxf", "bridge_cut")
        assert _numbers(bridge) == (40.0, 5.0, 1000, 3)
        assert _numbers(_row(thin, "release.dxf", "bridge_cut"))[3] == 2
        assert f"({THESIS_STACK_MM:g} mm) for 0.68 mm" in bridge["source"] and "calibrate on the coupon" in bridge["source"]
        # the films and adhesive are the thesis's: Table 1 as it is
        for file, process in (("01_pouch_top.dxf", "cut_bond"), ("02_adhesive_top.dxf", "cut")):
            assert _row(table, file, process)["source"] == TABLE_1


def test_a_layer_of_table_1_thickness_keeps_table_1_exactly(tmp_path):
    rows, _ = _rows(DESIGNS / "manipulator_3dof.yaml", tmp_path)
    design = load_design(DESIGNS / "manipulator_3dof.yaml")
    materials = {layer.name: layer.material for layer in design.layers}
    seen = set()
    for row in rows:
        key = (materials.get(row["layer"], ""), row["process"])
        if row["file"] != "coupon.dxf" and key in TABLE_1_ROWS:
            assert _numbers(row) == (*TABLE_1_ROWS[key], 1), row
            assert row["source"] == TABLE_1, row
            seen.add(key)
    assert seen == set(TABLE_1_ROWS)


def test_the_sheet_names_the_stock_by_its_real_thickness():
    thick = fabrication_text(build_laminate(load_design(CORE_0P4)))
    assert "FR4 glass-epoxy sheet, 0.4 mm |" in thick
    assert "1331T59" not in thick and "0.01 in" not in thick  # the catalogue part is 0.254 mm: not this sheet
    shipped = fabrication_text(build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml")))
    assert "FR4 glass-epoxy sheet, 0.254 mm (McMaster 1331T59, 0.01 in)" in shipped
    assert "silicone transfer adhesive, 0.05 mm (Adhesive Research AR7876)" in shipped


def test_thicker_and_thinner_films_follow_by_speed_then_power():
    tpu = BUILTIN_MATERIALS["tpu"]
    # 0.06 mm plies: 4/3 of the 0.045 mm assumed for Table 1, so 3/4 of its speeds; 0.03 mm plies: 3/2
    # of its speeds, past 100 % for both, so 100 % and the rest off the power (80 x 2/3, 60 x 100/120)
    for ply, cut_bond, bond in ((0.06, (80.0, 75.0), (60.0, 60.0)), (0.03, (53.3, 100.0), (50.0, 100.0))):
        expectations: tuple[tuple[Process, tuple[float, float]], ...] = (("cut_bond", cut_bond), ("bond", bond))
        for process, expected in expectations:
            setting = tpu.setting_for(process, 2 * ply)
            assert setting is not None
            assert (setting.power_pct, setting.speed_pct, setting.passes) == (*expected, 1), (ply, process)
            assert "calibrate on the coupon" in setting.source and f"for {2 * ply:g} mm by speed" in setting.source


def test_a_setting_of_no_stated_thickness_is_used_as_given():
    """A lab's own setting (calibrated on the coupon, say) is not scaled again."""
    own = LaserSetting(power_pct=45, speed_pct=4, ppi=1000, passes=2, source="our coupon, 0.4 mm")
    assert at_thickness(own, "cut", 0.4) == own
    assert at_thickness(own, "cut", 1.0) == own


@given(thickness=st.floats(min_value=0.02, max_value=10.0))
def test_a_through_cut_gets_the_fewest_passes_of_at_most_one_reference_depth(thickness):
    table_1 = BUILTIN_MATERIALS["fr4"].laser["cut"]
    derived = at_thickness(table_1, "cut", thickness)
    assert (derived.power_pct, derived.ppi) == (table_1.power_pct, table_1.ppi)
    if math.isclose(thickness, FR4_THICKNESS_MM, abs_tol=1e-6):
        assert derived == table_1
        return
    assert derived.thickness_mm == thickness
    # the passes each reference depth needs, the fewest that cut it through (at least Table 1's one)
    needed = max(1, math.ceil(thickness / (FR4_THICKNESS_MM * CUT_DEPTH_PER_PASS) - 1e-6))
    if needed <= MAX_PASSES:
        assert (derived.passes, derived.speed_pct) == (needed, table_1.speed_pct)
    else:  # no more passes than a setting takes: the same energy per length, slower
        assert derived.passes == MAX_PASSES
        slack = SETTING_STEP_PCT / derived.speed_pct
        assert derived.passes / derived.speed_pct == pytest.approx(needed / table_1.speed_pct, rel=slack)


@given(thickness=st.floats(min_value=0.02, max_value=1.0), process=st.sampled_from(["bond", "cut_bond"]))
def test_a_weld_gets_energy_per_length_in_proportion_to_thickness(thickness, process):
    table_1 = BUILTIN_MATERIALS["tpu"].laser[process]
    assert table_1.thickness_mm is not None
    derived = at_thickness(table_1, process, thickness)
    assert derived.passes == table_1.passes and derived.speed_pct <= 100.0
    energy = derived.power_pct / derived.speed_pct / (table_1.power_pct / table_1.speed_pct)
    target = (thickness / table_1.thickness_mm) ** WELD_ENERGY_EXPONENT
    # within the rounding of power and speed to SETTING_STEP_PCT
    slack = SETTING_STEP_PCT / derived.speed_pct + SETTING_STEP_PCT / derived.power_pct
    assert energy == pytest.approx(target, rel=slack)


@pytest.mark.parametrize("seed", [1, 6, 17])
def test_generated_designs_on_a_core_of_any_thickness_derive_its_cut(seed):
    rng = random.Random(4400 + seed)
    data = random_design_data(rng, ("chain", "tree", "polygon")[seed % 3])
    core = round(rng.uniform(0.1, 1.6), 3)
    layers = [layer.model_dump() for layer in design_from_data(data).layers]
    for layer in layers:
        if layer["role"] == "rigid":
            layer["thickness_mm"] = core
    laminate = build_laminate(design_from_data({**data, "stack": {"layers": layers}}))
    rows = {(r.file, r.process): r for r in file_rows(laminate)}
    cut = next(r for (file, process), r in rows.items() if process == "cut" and r.material == "fr4")
    assert cut.passes == max(1, math.ceil(core / FR4_THICKNESS_MM - 1e-9)), core
    assert f"for {core:g} mm by passes" in cut.source and "calibrate on the coupon" in cut.source
    stack = sum(layer["thickness_mm"] * layer.get("plies", 1) for layer in layers)
    assert rows[("release.dxf", "bridge_cut")].passes == max(2, math.ceil(2 * stack / THESIS_STACK_MM - 1e-9))
    text = fabrication_text(laminate)
    assert f"FR4 glass-epoxy sheet, {core:g} mm" in text and "1331T59" not in text
