"""The test coupon, read back from ``coupon.dxf`` with ezdxf and shapely and from
``cut_settings.csv``: one settings row per layer and process, each stock's at its thickness
(derived where Table 1 has none); a kerf square per stock; the channel ladder opened by the
scalpel, not by a sealing cut; the test joint's release through the empty moat, exactly as its
own ``release.dxf`` would cut it, with the real passes; a channel across a bending gap; no sealing
pen across a mouth. On the shipped designs, a 0.4 mm core, two adhesive thicknesses and
generated designs."""

from __future__ import annotations

import copy
import csv
import random
from pathlib import Path

import ezdxf
import pytest
import shapely
from ezdxf.entities import LWPolyline
from shapely import affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from conftest import DESIGNS
from export.dxf import write_cut_files
from export.fabrication import fabrication_text
from export.files import COUPON_FILE, RELEASE_FILE
from export.settings import file_rows, write_settings
from invariants import check_laminate
from laminate.design.spec import Design, design_from_data, load_design
from laminate.design.stack import PathProcess, film_cut_setting
from laminate.layout.build import build_laminate
from laminate.layout.coupon import BOND_SPACINGS_MM, KERF_SQUARE_MM, TEST_JOINT_PREFIX, Coupon, build_coupon, coupon_stocks
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate
from random_designs import random_design_data

CORE_0P4 = Path(__file__).parent / "designs" / "core_0p4mm.yaml"
SEALING: tuple[PathProcess, ...] = ("bond", "cut_bond", "film_cut")
TOL_MM = 1e-5


def _shapes(path: Path, layer: str) -> list[BaseGeometry]:
    """Every LWPOLYLINE of ``layer``: closed ones as polygons, open ones as lines."""
    out: list[BaseGeometry] = []
    for e in ezdxf.readfile(path).modelspace():
        if e.dxf.layer == layer and isinstance(e, LWPolyline):
            points = list(e.get_points("xy"))
            out.append(Polygon(points) if e.closed else LineString(points))
    return out


def _line(shape: BaseGeometry) -> BaseGeometry:
    return shape.exterior if isinstance(shape, Polygon) else shape


def _layers(path: Path) -> set[str]:
    return {e.dxf.layer for e in ezdxf.readfile(path).modelspace()}


def _written(laminate: Laminate, folder: Path) -> tuple[Path, list[dict[str, str]]]:
    write_cut_files(laminate, folder)
    write_settings(laminate, folder)
    with open(folder / "cut" / "cut_settings.csv", newline="", encoding="utf-8") as handle:
        rows = [r for r in csv.DictReader(handle) if r["file"] == COUPON_FILE]
    return folder / "cut" / COUPON_FILE, rows


def _numbers(row: dict[str, str]) -> tuple[float, float, int, int]:
    return float(row["power_pct"]), float(row["speed_pct"]), int(row["ppi"]), int(row["passes"])


def _on_coupon(coupon: Coupon, geometry: BaseGeometry) -> BaseGeometry:
    return affinity.translate(geometry, *coupon.joint_offset)


def _two_adhesives() -> Design:
    data = {"name": "two_adhesives", "linkage": {"chain": {"base": {"length_mm": 40, "width_mm": 32}, "links": [
        {"name": "arm", "length_mm": 40, "joint": {"name": "j", "gap_mm": 1.5, "pouch": {"length_mm": 12, "width_mm": 12}}}]}}}
    layers = [layer.model_dump() for layer in load_design(DESIGNS / "single_joint.yaml").layers]
    layers[3]["thickness_mm"] = 0.1  # the bottom adhesive twice the top's
    return design_from_data({**data, "stack": {"layers": layers}})


DESIGN_CASES = {
    "manipulator_3dof": lambda: load_design(DESIGNS / "manipulator_3dof.yaml"),
    "core_0p4mm": lambda: load_design(CORE_0P4),
    "two_adhesives": _two_adhesives,
}


@pytest.mark.parametrize("case", sorted(DESIGN_CASES))
def test_each_coupon_layer_has_its_row_at_its_stock_thickness(case, tmp_path):
    design = DESIGN_CASES[case]()
    laminate = build_laminate(design)
    path, rows = _written(laminate, tmp_path)
    assert {f"{r['layer']}_{r['process']}" for r in rows} == _layers(path)
    assert len(rows) == len(_layers(path)), "one row per layer and process"
    coupon = build_coupon(design)
    library = design.material_library
    stocks = {stock.layer: stock for stock in coupon_stocks(design)}
    for row in (r for r in rows if not r["layer"].startswith(TEST_JOINT_PREFIX)):
        assert float(row["kerf_mm"]) == 0.0, "the coupon's pieces are drawn nominal: they measure the kerf"
        stock = stocks[row["layer"]]
        material = library[stock.material]
        if row["process"] == "film_cut":
            cut_bond = material.setting_for("cut_bond", stock.thickness_mm)
            assert cut_bond is not None
            setting = film_cut_setting(cut_bond, 1, False)
        else:
            own = material.setting_for(row["process"], stock.thickness_mm)  # type: ignore[arg-type]  # a process name
            assert own is not None
            setting = own
        assert _numbers(row) == (setting.power_pct, setting.speed_pct, setting.ppi, setting.passes), row
        assert row["source"] == setting.source
        # and a kerf square of it at its nominal side, cut as that stock's sheets are
        process = "cut_bond" if row["process"] == "film_cut" else row["process"]
        if process in ("cut", "cut_bond"):
            squares = [p for p in _shapes(path, f"{row['layer']}_{process}")
                       if isinstance(p, Polygon) and abs(p.area - KERF_SQUARE_MM ** 2) < 1e-6]
            assert len(squares) == 1, row["layer"]
    # the test joint's rows are exactly those its own files would have
    joint_rows = [r for r in rows if r["layer"].startswith(TEST_JOINT_PREFIX)]
    own_rows = file_rows(coupon.test_joint)
    assert len(joint_rows) == len(own_rows)
    for got, want in zip(joint_rows, own_rows, strict=True):
        assert got["layer"] == TEST_JOINT_PREFIX + want.layer and got["process"] == want.process
        assert _numbers(got) == (want.power_pct, want.speed_pct, want.ppi, want.passes)
        assert float(got["kerf_mm"]) == want.kerf_mm and got["source"] == want.source


def test_a_thick_core_and_a_second_adhesive_thickness_are_on_the_coupon(tmp_path):
    _, rows = _written(build_laminate(load_design(CORE_0P4)), tmp_path / "core")
    (fr4,) = [r for r in rows if r["layer"] == "fr4"]
    assert _numbers(fr4)[3] == 2 and "for 0.4 mm" in fr4["source"] and "calibrate on the coupon" in fr4["source"]
    path, rows = _written(build_laminate(_two_adhesives()), tmp_path / "adhesives")
    for layer, passes in (("silicone_adhesive_0.05mm", 1), ("silicone_adhesive_0.1mm", 2)):
        (row,) = [r for r in rows if r["layer"] == layer]
        assert _numbers(row)[3] == passes, layer
        assert (passes > 1) == ("for 0.1 mm" in row["source"]), row["source"]
        assert any(isinstance(p, Polygon) and abs(p.area - KERF_SQUARE_MM ** 2) < 1e-6 for p in _shapes(path, f"{layer}_cut"))


def test_the_channel_ladder_is_opened_by_the_scalpel_not_by_a_sealing_cut(tmp_path):
    laminate = build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml"))
    path, _ = _written(laminate, tmp_path)
    coupon = build_coupon(laminate.design)
    rungs = [p for p in _shapes(path, "tpu_bond") if isinstance(p, LineString)]
    assert len(rungs) == 2 * len(BOND_SPACINGS_MM)
    (film_cut,) = _shapes(path, "tpu_film_cut")
    assert isinstance(film_cut, LineString) and not film_cut.is_closed, "the film cut leaves the top edge to the scalpel"
    slots = [p for p in _shapes(path, "tpu_bond") if isinstance(p, Polygon)]
    assert len(slots) == len(coupon.channel_rungs)
    scalpel = LineString([film_cut.coords[-1], film_cut.coords[0]])  # the top edge between the cut's two ends
    sealing = [s for process in ("film_cut", "cut_bond") for s in _shapes(path, f"tpu_{process}")]
    for slot in slots:
        assert scalpel.crosses(slot), "the scalpel's line opens every channel"
        assert all(s.boundary.distance(slot) > 0.0 if isinstance(s, Polygon) else s.distance(slot) > 0.0 for s in sealing)


def test_the_coupon_releases_its_test_joint_through_the_moat_as_release_dxf_does(tmp_path):
    design = load_design(CORE_0P4)
    path, rows = _written(build_laminate(design), tmp_path / "coupon")
    coupon = build_coupon(design)
    joint = coupon.test_joint
    # the same design built as a part: its release.dxf, moved onto the coupon
    write_cut_files(joint, tmp_path / "part")
    release = tmp_path / "part" / "cut" / RELEASE_FILE
    for process in ("film_cut", "bridge_cut"):
        got = _shapes(path, f"{TEST_JOINT_PREFIX}{RELEASE_LAYER}_{process}")
        want = [_on_coupon(coupon, s) for s in _shapes(release, process)]
        assert got and len(got) == len(want), process
        for a, b in zip(got, want, strict=True):
            assert a.equals_exact(b, TOL_MM), process
    # the film cut runs through the empty moat: it meets the FR4 only at the bridges
    fr4 = next(layer.name for layer in joint.layers if layer.role == "rigid")
    film = shapely.union_all([_line(s) for s in _shapes(path, f"{TEST_JOINT_PREFIX}{RELEASE_LAYER}_film_cut")])
    rigid_left = _on_coupon(coupon, joint.sheet.difference(joint.removed[fr4])).buffer(-TOL_MM)
    bridges = _on_coupon(coupon, shapely.union_all(joint.bridges))
    on_fr4 = film.intersection(rigid_left)
    assert on_fr4.length > 0 and on_fr4.difference(bridges).length < TOL_MM
    # with the real passes: a film-cut pass per pouch sheet and one for the adhesive edge; the
    # bridges through the whole 0.68 mm stack
    passes = {r["process"]: int(r["passes"]) for r in rows if r["layer"] == TEST_JOINT_PREFIX + RELEASE_LAYER}
    assert passes == {"film_cut": 3, "bridge_cut": 3}
    section = fabrication_text(build_laminate(design)).split("## Test coupon")[1]
    assert "release through the moat" in section and "film_cut 3 passes, bridge_cut 3 passes" in section
    assert "the bottom one after the top" in section


def test_the_coupon_carries_a_channel_across_a_bending_gap(tmp_path):
    design = load_design(DESIGNS / "manipulator_3dof.yaml")
    path, _ = _written(build_laminate(design), tmp_path)
    coupon = build_coupon(design)
    first, second = coupon.test_joint.linkage.joints[:2]
    gap_1, gap_2 = (_on_coupon(coupon, j.gap) for j in (first, second))
    for layer in (x for x in coupon.test_joint.layers if x.role == "pouch"):
        regions = [p for p in _shapes(path, f"{TEST_JOINT_PREFIX}{layer.name}_bond") if isinstance(p, Polygon)]
        # joint 2's pouch spans its own gap, and its channel crosses joint 1's gap from side to side
        across = [r for r in regions if r.intersects(gap_2) and r.intersects(gap_1)]
        assert len(across) == 1, layer.name
        assert across[0].difference(gap_1).geom_type == "MultiPolygon", "the channel runs from one side of the gap to the other"
    section = fabrication_text(build_laminate(design)).split("## Test coupon")[1]
    assert "channel across a bending gap" in section and "flow check" in section


def test_the_sheet_opens_the_test_joint_mouths_with_the_scalpel(tmp_path):
    design = load_design(DESIGNS / "manipulator_3dof.yaml")
    section = fabrication_text(build_laminate(design)).split("## Test coupon")[1].split("\n## ")[0]
    assert "cut each mouth's film tab with a scalpel flush with the FR4 edge" in section
    assert "flow check" in section


def test_no_sealing_pen_crosses_a_test_joint_mouth(tmp_path):
    design = load_design(DESIGNS / "manipulator_3dof.yaml")
    path, _ = _written(build_laminate(design), tmp_path)
    coupon = build_coupon(design)
    outline = _on_coupon(coupon, coupon.test_joint.linkage.outline)
    for layer in (x for x in coupon.test_joint.layers if x.role == "pouch"):
        regions = [p for p in _shapes(path, f"{TEST_JOINT_PREFIX}{layer.name}_bond") if isinstance(p, Polygon)]
        mouths = [r.difference(outline).buffer(-TOL_MM) for r in regions if not outline.covers(r)]
        assert mouths, layer.name
        # the sheet's own pens, and the release's, which goes through every sheet
        mine = [f"{TEST_JOINT_PREFIX}{layer.name}_{p}" for p in SEALING] + [f"{TEST_JOINT_PREFIX}{RELEASE_LAYER}_film_cut"]
        for name in mine:
            for shape in _shapes(path, name):
                for mouth in mouths:
                    assert not _line(shape).intersects(mouth), (name, "crosses a mouth")


@pytest.mark.parametrize("seed", [2, 9, 14])
@pytest.mark.parametrize("family", ["chain", "tree", "polygon"])
def test_generated_designs_have_a_test_joint_that_passes_the_rules(family, seed):
    data = random_design_data(random.Random(9100 + seed), family)
    for style in ("edge", "barb"):
        styled = copy.deepcopy(data)
        styled["ports"] = {**styled.get("ports", {}), "style": style}
        joint = build_coupon(design_from_data(styled)).test_joint
        check_laminate(joint)
        assert len(joint.linkage.joints) == 2
