"""Both plies free round each tube: read back from the cut files, no adhesive layer keeps any
adhesive under a port's tube zone. The zone is found from the files alone: an edge mouth is where
a pouch layer's bond ring crosses the part outline, the zone its drawn
width and a weld, ``mouth_depth_mm`` deep (taken at 0.7 of it, the least a mouth edge skewed by
up to 45 degrees leaves square to it); a barb pad is a circle round its barb hole, the pad and its
weld. The adhesive's cut region is every closed ``cut`` polyline of its file but the sheet's, grown
back by half its kerf (cut_settings.csv)."""

from __future__ import annotations

import csv
import random
from pathlib import Path
from typing import cast

import ezdxf
import pytest
import shapely
import yaml
from ezdxf.entities import LWPolyline
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from conftest import DESIGNS, SHIPPED, design_for
from export.dxf import write_cut_files
from export.settings import write_settings
from laminate.design.spec import Design, design_from_data
from laminate.layout.build import build_laminate
from random_designs import FAMILIES, random_design_data

SKEWED_DEPTH = 0.7  # cos 45 deg, rounded down
TOL_MM = 1e-3  # the files round coordinates to 1e-6 mm; kerf offsets are mitred


def _settings(cut: Path) -> list[dict[str, str]]:
    with open(cut / "cut_settings.csv", newline="") as handle:
        return list(csv.DictReader(handle))


def _closed(path: Path, layer: str) -> list[Polygon]:
    lines = [cast(LWPolyline, e) for e in ezdxf.readfile(path).modelspace().query("LWPOLYLINE")]
    return [Polygon(list(e.get_points("xy"))) for e in lines if e.dxf.layer == layer and e.closed]


def _cut_region(path: Path, kerf_mm: float) -> BaseGeometry:
    """What the laser removes from an adhesive sheet, bar the sheet's edge: the cut rings read
    even-odd (a ring inside another is a hole in it), grown back by half the kerf."""
    rings = sorted(_closed(path, "cut"), key=lambda p: -p.area)[1:]  # the largest is the sheet outline
    region: BaseGeometry = Polygon()
    for ring in rings:
        region = region.symmetric_difference(ring)
    return region.buffer(kerf_mm / 2.0, join_style="mitre")


def tube_zones(cut: Path, design: Design, outline: Polygon, files: dict[str, str]) -> list[BaseGeometry]:
    """Every port's tube zone found from the pouch layers' (and barb-hole) files."""
    weld = {r["file"]: float(r["bond_width_mm"]) for r in _settings(cut) if r["process"] == "bond"}
    ports = design.ports
    zones: list[BaseGeometry] = []
    for pouch, holes in files.items():
        rings = _closed(cut / pouch, "bond")
        if ports.style == "barb":
            doc = ezdxf.readfile(cut / holes)
            centres = [(c.dxf.center.x, c.dxf.center.y) for c in doc.modelspace().query("CIRCLE") if c.dxf.layer == "cut"
                       and c.dxf.radius < ports.barb_flange_mm / 2.0]
            pad = ports.barb_flange_mm / 2.0 + ports.pad_margin_mm
            zones += [Point(c).buffer(pad + weld[pouch] / 2.0 - TOL_MM) for c in centres]
            continue
        for ring in rings:
            crossing = ring.intersection(outline.exterior)
            pieces = [g for g in getattr(crossing, "geoms", [crossing]) if isinstance(g, LineString) and g.length > 0]
            if not pieces:
                continue
            (mouth,) = pieces  # the drawn width along the edge: a weld's half more each side
            stretch = (mouth.length + weld[pouch]) / mouth.length
            grown = affinity.scale(mouth, stretch, stretch)
            band = grown.buffer(SKEWED_DEPTH * ports.mouth_depth_mm, cap_style="flat")
            zone = ring.buffer(weld[pouch] / 2.0 - TOL_MM, join_style="mitre").intersection(outline).intersection(band)
            zones.append(zone)
    return zones


def check_plies_free(design: Design, out: Path) -> int:
    """Build and write the files, then check every adhesive file against every tube zone.
    Returns the number of zones checked."""
    laminate = build_laminate(design)
    write_cut_files(laminate, out)
    write_settings(laminate, out)
    cut = out / "cut"
    rows = _settings(cut)
    files = {}
    for index, layer in enumerate(laminate.layers, start=1):
        if layer.role == "pouch":
            files[f"{index:02d}_{layer.name}.dxf"] = f"{index:02d}_{layer.name}_barb_holes.dxf"
    zones = tube_zones(cut, design, laminate.linkage.outline, files)
    assert len(zones) == len(laminate.channels)
    for index, layer in enumerate(laminate.layers, start=1):
        if layer.role != "adhesive":
            continue
        name = f"{index:02d}_{layer.name}.dxf"
        kerf = float(next(r["kerf_mm"] for r in rows if r["file"] == name and r["process"] == "cut"))
        removed = _cut_region(cut / name, kerf)
        for zone in zones:
            glued = zone.difference(removed)
            assert glued.area < 1e-4, (name, glued.area, glued.representative_point().wkt)
    return len(zones)


@pytest.mark.parametrize("style", ["edge", "barb"])
@pytest.mark.parametrize("key", SHIPPED)
def test_no_adhesive_under_any_tube_zone_of_the_shipped_designs(key, style, tmp_path):
    data = yaml.safe_load((DESIGNS / f"{key}.yaml").read_text())
    data["ports"] = {**data.get("ports", {}), "style": style}
    design = design_from_data(data, key)
    assert check_plies_free(design, tmp_path) == 2 * len(design.joints)


@pytest.mark.parametrize("family", FAMILIES)
def test_no_adhesive_under_any_tube_zone_of_generated_designs(family, tmp_path):
    for seed in range(4):
        data = random_design_data(random.Random(7300 + seed), family)
        design = design_from_data(data, f"<{data['name']}>")
        if not any(layer.role == "adhesive" for layer in design.layers):
            continue
        check_plies_free(design, tmp_path / f"{family}{seed}")


def test_the_zone_reaches_the_insertion_depth_across_the_mouth_and_its_welds():
    """On the shipped 3-DOF each mouth's zone is the mouth's drawn width and a weld wide and
    reaches mouth_depth_mm (4 mm) inward of the part edge."""
    laminate = build_laminate(design_for("manipulator_3dof"))
    ports = laminate.design.ports
    weld = laminate.design.material_library["tpu"].weld_width_mm("bond")
    edge = laminate.linkage.outline.exterior
    for c in laminate.channels:
        assert c.tube_zone is not None
        inside = c.tube_zone.intersection(laminate.linkage.outline)
        crossing = edge.intersection(c.port)
        assert crossing.length == pytest.approx(ports.mouth_open_mm + weld, abs=1e-6)
        assert edge.intersection(c.tube_zone).length == pytest.approx(ports.mouth_open_mm + 2 * weld, abs=1e-6)
        assert shapely.hausdorff_distance(inside, edge.intersection(inside)) == pytest.approx(ports.mouth_depth_mm, abs=1e-6)
