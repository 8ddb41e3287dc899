"""Ports a tube fits, read back from the written files with ezdxf and
shapely: each pouch's sealed region (pouch, channel, mouth) crosses the release outline in a
mouth wide enough for the tube laid flat; top and bottom mouths a tube and its clearance apart;
barb holes in their own file per pouch layer, inside their pads with the land. On the shipped
designs and on generated ones. (The test coupon: tests/test_coupon.py.)"""

from __future__ import annotations

import copy
import csv
import math
import random
from pathlib import Path

import ezdxf
import pytest
import yaml
from shapely.geometry import LineString, Point, Polygon

from conftest import DESIGNS
from export.dxf import write_cut_files
from export.fabrication import fabrication_text
from export.files import RELEASE_FILE, barb_hole_file_name
from export.settings import write_settings
from invariants import closed_film_cut
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate, face_of_layer
from random_designs import random_design_data

TOL_MM = 1e-5


def _entities(path: Path, layer: str | None = None) -> list:
    return [e for e in ezdxf.readfile(path).modelspace() if layer is None or e.dxf.layer == layer]


def _closed(path: Path, layer: str) -> list[Polygon]:
    return [Polygon(list(e.get_points("xy"))) for e in _entities(path, layer) if e.dxftype() == "LWPOLYLINE" and e.closed]


def _release_outline(cut: Path) -> Polygon:
    """The outline the release film cut follows, its gaps at the edge mouths bridged."""
    lines = [LineString(list(e.get_points("xy")) + (list(e.get_points("xy"))[:1] if e.closed else []))
             for e in _entities(cut / RELEASE_FILE, "film_cut")]
    return closed_film_cut(lines)


def _circles(path: Path, layer: str) -> list[tuple[Point, float]]:
    return [(Point(e.dxf.center.x, e.dxf.center.y), e.dxf.radius) for e in _entities(path, layer) if e.dxftype() == "CIRCLE"]


def _written(laminate: Laminate, folder: Path) -> Path:
    write_cut_files(laminate, folder)
    write_settings(laminate, folder)
    return folder / "cut"


def _weld(laminate: Laminate) -> float:
    return max(laminate.design.material_of(layer).weld_width_mm("bond") for layer in laminate.layers if layer.role == "pouch")


def _mouths(laminate: Laminate, cut: Path) -> dict[str, list[LineString]]:
    """face -> where each sealed region of that face's pouch file crosses the release film cut."""
    edge = _release_outline(cut).exterior
    out: dict[str, list[LineString]] = {}
    for index, layer in enumerate(laminate.layers, start=1):
        if layer.role != "pouch":
            continue
        face = face_of_layer(laminate.design, layer.name)
        regions = list(_closed(cut / f"{index:02d}_{layer.name}.dxf", "bond"))
        crossings = []
        for region in regions:
            hit = edge.intersection(region)
            pieces = [g for g in getattr(hit, "geoms", [hit]) if isinstance(g, LineString) and g.length > TOL_MM]
            assert len(pieces) <= 1, (layer.name, "a sealed region crosses the release outline once")
            crossings += pieces
        # every pouch's region crosses it, and only the pouches' regions do
        assert len(crossings) == len(laminate.linkage.joints), layer.name
        out[face] = crossings
    return out


def check_edge_ports(laminate: Laminate, cut: Path) -> None:
    ports = laminate.design.ports
    need = math.pi * ports.tube_od_mm / 2.0 + ports.mouth_margin_mm
    mouths = _mouths(laminate, cut)
    for face, crossings in mouths.items():
        for mouth in crossings:
            assert mouth.length - _weld(laminate) >= need - 1e-4, (face, mouth.length)
    tops = [m.interpolate(0.5, normalized=True) for m in mouths["top"]]
    bottoms = [m.interpolate(0.5, normalized=True) for m in mouths["bottom"]]
    apart = min(t.distance(b) for t in tops for b in bottoms)
    assert apart >= ports.tube_od_mm + ports.face_clearance_mm - 1e-4


def check_barb_ports(laminate: Laminate, cut: Path) -> None:
    ports = laminate.design.ports
    centres = {}
    for index, layer in enumerate(laminate.layers, start=1):
        if layer.role != "pouch":
            continue
        face = face_of_layer(laminate.design, layer.name)
        holes_file = cut / barb_hole_file_name(index, layer.name)
        holes = _circles(holes_file, "cut")
        assert len(holes) == len(laminate.linkage.joints), layer.name
        pads = _closed(cut / f"{index:02d}_{layer.name}.dxf", "bond")
        kerf = laminate.kerf_mm[layer.name]
        for centre, radius in holes:
            assert radius == pytest.approx(ports.barb_od_mm / 2.0 - kerf / 2.0, abs=1e-6)
            (pad,) = [p for p in pads if p.covers(centre)]
            hole = centre.buffer(ports.barb_od_mm / 2.0, quad_segs=32)
            land = hole.exterior.distance(pad.exterior) - _weld(laminate) / 2.0
            assert pad.covers(hole) and land >= ports.barb_land_mm - 1e-4
            # the release never opens a barb's pad
            assert _release_outline(cut).covers(pad)
        centres[face] = [c for c, _ in holes]
    apart = min(t.distance(b) for t in centres["top"] for b in centres["bottom"])
    assert apart >= ports.barb_flange_mm + ports.face_clearance_mm - 1e-4


def _design(name: str, **ports) -> dict:
    data = yaml.safe_load((DESIGNS / f"{name}.yaml").read_text())
    data["ports"] = {**data.get("ports", {}), **ports}
    return data


@pytest.mark.parametrize("name", ["single_joint", "manipulator_3dof"])
def test_edge_mouths_cross_the_release_outline_wide_enough_and_apart(name, tmp_path):
    laminate = build_laminate(design_from_data(_design(name)))
    check_edge_ports(laminate, _written(laminate, tmp_path))


@pytest.mark.parametrize("ports",
                         [{"tube_od_mm": 2.4, "face_clearance_mm": 1.5}, {"mouth_margin_mm": 1.0}, {"side_at_mm": [0, 0]}])
def test_edge_mouths_follow_the_named_tube_clearance_and_side(ports, tmp_path):
    laminate = build_laminate(design_from_data(_design("manipulator_3dof", **ports)))
    check_edge_ports(laminate, _written(laminate, tmp_path))
    if "side_at_mm" in ports:  # on the base's back edge, x = 0
        assert all(abs(c.port_centre[0]) < 1e-6 for c in laminate.channels)


def test_mouths_may_stand_on_another_link(tmp_path):
    data = _design("manipulator_3dof", link="link3")
    data["linkage"]["chain"]["links"][-1]["length_mm"] = 80
    laminate = build_laminate(design_from_data(data))
    tip = laminate.linkage.link("link3").polygon.buffer(1e-6)
    assert all(tip.covers(c.port.intersection(laminate.linkage.outline)) for c in laminate.channels)
    check_edge_ports(laminate, _written(laminate, tmp_path))


def test_barb_holes_are_their_own_file_per_pouch_layer_inside_their_pads(tmp_path):
    laminate = build_laminate(design_from_data(_design("manipulator_3dof", style="barb")))
    cut = _written(laminate, tmp_path)
    check_barb_ports(laminate, cut)
    sheet = fabrication_text(laminate)
    with open(cut / "cut_settings.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    for index, layer in enumerate(laminate.layers, start=1):
        if layer.role == "pouch":
            name = barb_hole_file_name(index, layer.name)
            assert f"`cut/{name}`" in sheet  # named in the job table and the steps
            (row,) = [r for r in rows if r["file"] == name]
            assert row["process"] == "cut" and row["material"].startswith(layer.material)
    # cut before the plies are pressed: the barb files come right after the fixture
    jobs = [line.split("|")[2].strip() for line in sheet.splitlines() if line.startswith("| ") and "`cut/" in line.split("|")[2]]
    assert jobs[0] == "`cut/fixture.dxf`" and all("barb_holes" in j for j in jobs[1:3])


def test_the_port_table_lists_the_ports_in_order_along_their_edge():
    laminate = build_laminate(design_from_data(_design("manipulator_3dof")))
    sheet = fabrication_text(laminate)
    table = sheet[sheet.index("## Ports"):].splitlines()
    rows = [line for line in table if line.startswith("| ") and line[2].isdigit()]
    along = [float(r.split("|")[2]) for r in rows]
    assert len(rows) == len(laminate.channels) and along == sorted(along)
    labels = [r.split("|")[3].strip() for r in rows]
    assert sorted(labels) == sorted(c.label_text() for c in laminate.channels)


@pytest.mark.parametrize("seed", [3, 4, 5, 11, 13, 20])
def test_generated_designs_have_ports_a_tube_fits(seed, tmp_path):
    data = random_design_data(random.Random(7000 + seed), ("chain", "tree", "polygon")[seed % 3])
    for style in ("edge", "barb"):
        styled = copy.deepcopy(data)
        styled["ports"]["style"] = style
        laminate = build_laminate(design_from_data(styled))
        cut = _written(laminate, tmp_path / style)
        (check_edge_ports if style == "edge" else check_barb_ports)(laminate, cut)


def test_a_barb_design_builds_every_output(tmp_path):
    """``laminate build`` writes every output of a barb design, its barb-hole files included."""
    from typer.testing import CliRunner

    from laminate.app.cli import app

    path = tmp_path / "barb.yaml"
    path.write_text(yaml.safe_dump(_design("single_joint", style="barb"), sort_keys=False))
    result = CliRunner().invoke(app, ["build", str(path), "-o", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    cut = tmp_path / "out" / "cut"
    assert (cut / "01_pouch_top_barb_holes.dxf").exists() and (cut / "05_pouch_bottom_barb_holes.dxf").exists()
    assert (tmp_path / "out" / "preview.png").exists()
