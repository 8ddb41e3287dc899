"""Registration, the two-process release, the DXF headers and the operator's job table, read back
from the written files with ezdxf and shapely (not from the geometry objects), on the shipped
designs, generated chains and the outline-form designs."""

from __future__ import annotations

import csv
import functools
import json
import re
from pathlib import Path
from typing import Any

import ezdxf
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from conftest import SHIPPED, design_for, laminate_for
from export.dxf import write_cut_files
from export.fabrication import write_fabrication_sheet
from export.files import COUPON_FILE
from export.settings import write_settings
from invariants import closed_film_cut

KEYS = (*SHIPPED, "chain_1", "chain_3", "chain_8", "outline_oblique", "outline_three")
REGISTRATION = "registration"
TOL_MM = 1e-5  # the files round coordinates to 1e-6 mm
MITRE: dict[str, Any] = {"join_style": "mitre", "mitre_limit": 10.0}


@pytest.fixture(scope="module")
def folders(shipped_builds, tmp_path_factory):
    """key -> the build folder of that design (shipped: built by ``laminate build``)."""
    root = tmp_path_factory.mktemp("fabrication")

    @functools.cache
    def folder(key: str) -> Path:
        if key in shipped_builds:
            return shipped_builds[key]
        out = root / key
        laminate = laminate_for(key)
        for step in (write_cut_files, write_settings, write_fabrication_sheet):
            step(laminate, out)
        return out

    return folder


# --- reading the files back ------------------------------------------------------------------


def entities(path: Path, layer: str | None = None) -> list:
    return [e for e in ezdxf.readfile(path).modelspace() if layer is None or e.dxf.layer == layer]


def circles(path: Path, layer: str) -> list[tuple[float, float, float]]:
    return sorted((e.dxf.center.x, e.dxf.center.y, e.dxf.radius) for e in entities(path, layer) if e.dxftype() == "CIRCLE")


def closed(path: Path, layer: str) -> list[Polygon]:
    return [Polygon(list(e.get_points("xy"))) for e in entities(path, layer) if e.dxftype() == "LWPOLYLINE" and e.closed]


def open_lines(path: Path, layer: str) -> list[LineString]:
    return [LineString(list(e.get_points("xy"))) for e in entities(path, layer) if e.dxftype() == "LWPOLYLINE" and not e.closed]


def film_lines(path: Path) -> list[LineString]:
    """The release film cut: its ring, or its pieces where it stops short of the edge mouths."""
    out = []
    for e in entities(path, "film_cut"):
        points = list(e.get_points("xy"))
        out.append(LineString(points + points[:1] if e.closed else points))
    return out


def settings(cut: Path) -> list[dict[str, str]]:
    with open(cut / "cut_settings.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def kerf_of(cut: Path, file: str, process: str) -> float:
    (row,) = [r for r in settings(cut) if r["file"] == file and r["process"] == process]
    return float(row["kerf_mm"])


def flat(points) -> list[float]:
    return [v for point in points for v in point]


def registered(cut: Path) -> list[Path]:
    """Every file of the build's jobs: all but the test coupon, which is cut from scraps before
    them and registers with nothing but its own test joint's plate (tests/test_coupon.py checks it)."""
    return sorted(p for p in cut.glob("*.dxf") if p.name != COUPON_FILE)


def layer_files(cut: Path) -> list[Path]:
    return sorted(p for p in cut.glob("*.dxf") if re.match(r"\d\d_", p.name))


def sheet_cut_process(path: Path) -> str:
    return "cut_bond" if entities(path, "cut_bond") else "cut"


def nominal_sheet(path: Path, cut: Path) -> Polygon:
    """A layer file's sheet: its largest cut ring, back by half its kerf."""
    process = sheet_cut_process(path)
    ring = max(closed(path, process), key=lambda p: p.area)
    return ring.buffer(-kerf_of(cut, path.name, process) / 2, **MITRE)


# --- registration ----------------------------------------------------------------------------


@pytest.mark.parametrize("key", KEYS)
def test_every_file_carries_the_same_registration_holes_and_frame(key, folders):
    cut = folders(key) / "cut"
    files = registered(cut)
    assert {"fixture.dxf", "release.dxf", "laminate.dxf"} <= {p.name for p in files}
    reference = None
    for path in files:
        holes = [tuple(round(v, 6) for v in c) for c in circles(path, REGISTRATION)]
        (frame,) = closed(path, REGISTRATION)
        assert len(holes) == 4, path.name
        found = (holes, shapely.normalize(shapely.set_precision(frame, 1e-6)).wkb)
        reference = reference or found
        assert found == reference, f"{path.name} is registered differently"
        # the frame encloses everything the file fires
        for e in entities(path):
            if e.dxf.layer != REGISTRATION:
                assert frame.buffer(TOL_MM).covers(_shape(e)), (path.name, e.dxf.layer)
    # every layer cuts its alignment holes exactly there, at the nominal size less half its kerf
    centres = sorted((x, y) for x, y, _ in circles(files[0], REGISTRATION))
    radius = circles(files[0], REGISTRATION)[0][2]
    (frame,) = closed(files[0], REGISTRATION)
    axis = (frame.bounds[0] + frame.bounds[2]) / 2
    for path in layer_files(cut):
        process = sheet_cut_process(path)
        cut_holes = circles(path, process)
        if path.stem.endswith("_mirrored"):  # the layer seen from below: turned over about the frame's centre line
            cut_holes = [(2 * axis - x, y, r) for x, y, r in cut_holes]
        assert flat(sorted((x, y) for x, y, _ in cut_holes)) == pytest.approx(flat(centres), abs=TOL_MM), path.name
        half = kerf_of(cut, path.name, process) / 2
        assert all(r + half == pytest.approx(radius, abs=TOL_MM) for _, _, r in cut_holes), path.name
    assert radius * 2 == pytest.approx(design_for(key).fixtures.alignment_hole_diameter_mm, abs=TOL_MM)


@pytest.mark.parametrize("key", KEYS)
def test_fixture_cuts_pin_holes_at_the_alignment_holes_and_scores_the_sheet(key, folders):
    cut = folders(key) / "cut"
    fixture = cut / "fixture.dxf"
    design = design_for(key)
    pins = circles(fixture, "cut")
    holes = circles(fixture, REGISTRATION)
    assert flat((x, y) for x, y, _ in pins) == pytest.approx(flat((x, y) for x, y, _ in holes), abs=TOL_MM)
    half = kerf_of(cut, "fixture.dxf", "cut") / 2
    assert all(r + half == pytest.approx(design.fixtures.plate.pin_hole_diameter_mm / 2, abs=TOL_MM) for _, _, r in pins)
    # the scored outline is where every sheet comes out of the laser
    (score,) = closed(fixture, "mark")
    for path in layer_files(cut):
        assert score.symmetric_difference(nominal_sheet(path, cut)).area < 1e-4, path.name
    assert {e.dxf.layer for e in entities(fixture)} == {"cut", "mark", REGISTRATION}


# --- the release -----------------------------------------------------------------------------


def _fr4_from_files(cut: Path, key: str) -> tuple[Polygon, BaseGeometry, BaseGeometry]:
    """(part outline from the release film cut, FR4 left on the sheet, its bridges) from the files."""
    design = design_for(key)
    rigid = next(i for i, layer in enumerate(design.layers, start=1) if layer.role == "rigid")
    fr4 = next(p for p in layer_files(cut) if p.name.startswith(f"{rigid:02d}_"))
    film = closed_film_cut(film_lines(cut / "release.dxf"))
    outline = film.buffer(-kerf_of(cut, "release.dxf", "film_cut") / 2, **MITRE)
    rings = sorted(closed(fr4, "cut"), key=lambda p: -p.area)
    kerf = kerf_of(cut, fr4.name, "cut")
    removed: BaseGeometry = shapely.Polygon()
    for ring in rings[1:]:  # the largest is the sheet
        removed = removed.symmetric_difference(ring)
    removed = removed.buffer(kerf / 2, **MITRE)
    holes = shapely.union_all([Point(x, y).buffer(r + kerf / 2) for x, y, r in circles(fr4, "cut")])
    material = rings[0].buffer(-kerf / 2, **MITRE).difference(removed).difference(holes)
    band = outline.buffer(design.fixtures.moat_mm, **MITRE).difference(outline)
    # FR4 left in the moat band: the bridges (an opening drops slivers of reconstruction round-off)
    kept = band.intersection(material).buffer(-0.01, **MITRE).buffer(0.01, **MITRE)
    bridges = [g for g in shapely.get_parts(kept) if g.area > 1e-2]
    return outline, material, shapely.union_all(bridges)


@pytest.mark.parametrize("key", KEYS)
def test_release_film_cut_follows_the_fr4_edge_and_its_fr4_cut_only_crosses_bridges(key, folders):
    cut = folders(key) / "cut"
    release = cut / "release.dxf"
    design = design_for(key)
    outline, fr4, bridges = _fr4_from_files(cut, key)
    assert not bridges.is_empty
    assert {e.dxf.layer for e in entities(release)} == {"film_cut", "bridge_cut", REGISTRATION}
    # the film cut never runs over FR4 except across a bridge
    over_fr4 = outline.exterior.intersection(fr4.difference(bridges.buffer(1e-3)).buffer(-1e-4))
    assert over_fr4.length < 1e-6, over_fr4
    # the FR4 cut: open paths within the named overlap of a bridge, severing every bridge
    cuts = open_lines(release, "bridge_cut")
    overlap = design.fixtures.release.bridge_overlap_mm
    zones = bridges.buffer(overlap + 1e-3, **MITRE)
    for line in cuts:
        assert zones.covers(line), line
    severed = bridges.difference(shapely.union_all(cuts).buffer(1e-4))
    assert len(shapely.get_parts(severed)) == 2 * len(shapely.get_parts(bridges))
    # so the FR4 process runs a small fraction of the outline: each bridge plus its overlaps
    fr4_length = sum(line.length for line in cuts)
    widths = [b.area / design.fixtures.moat_mm for b in shapely.get_parts(bridges)]
    assert sum(widths) < fr4_length <= sum(w + 4 * overlap for w in widths)
    assert fr4_length < 0.25 * outline.length


# --- headers and polylines -------------------------------------------------------------------


def _shape(entity):
    if entity.dxftype() == "CIRCLE":
        c, r = entity.dxf.center, entity.dxf.radius
        return shapely.box(c.x - r, c.y - r, c.x + r, c.y + r)  # a circle's bounds are its box's
    points = list(entity.get_points("xy"))
    return Polygon(points) if entity.closed else LineString(points)


@pytest.mark.parametrize("key", KEYS)
def test_extents_headers_match_the_entities_and_every_file(key, folders):
    cut = folders(key) / "cut"
    extents = set()
    for path in registered(cut):
        doc = ezdxf.readfile(path)
        bounds = shapely.union_all([_shape(e) for e in doc.modelspace()]).bounds
        assert tuple(doc.header["$EXTMIN"])[:2] == pytest.approx(bounds[:2], abs=1e-9), path.name
        assert tuple(doc.header["$EXTMAX"])[:2] == pytest.approx(bounds[2:], abs=1e-9), path.name
        extents.add(tuple(round(v, 9) for v in bounds))
    assert len(extents) == 1, "every file has the extents of the registration frame"


@pytest.mark.parametrize("key", KEYS)
def test_no_polyline_has_a_zero_length_segment(key, folders):
    cut = folders(key) / "cut"
    for path in sorted(cut.glob("*.dxf")):
        for e in entities(path):
            if e.dxftype() != "LWPOLYLINE":
                continue
            points = list(e.get_points("xy"))
            pairs = list(zip(points, points[1:] + (points[:1] if e.closed else []), strict=False))
            shortest = min(((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 for (x0, y0), (x1, y1) in pairs)
            assert shortest > 1e-6, (path.name, e.dxf.layer)


# --- the operator's sheet --------------------------------------------------------------------


def job_rows(sheet: str) -> tuple[list[str], list[list[str]]]:
    """The header and rows of the first table of the sheet."""
    lines = sheet.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    assert not any(line.startswith("## ") and "Job" not in line for line in lines[:start]), "the sheet opens with the job table"
    table = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        table.append([cell.strip() for cell in line.strip("|").split("|")])
    return table[0], table[2:]


@pytest.mark.parametrize("key", KEYS)
def test_the_sheet_opens_with_a_job_table_of_every_file(key, folders):
    out = folders(key)
    design = design_for(key)
    header, rows = job_rows((out / "fabrication.md").read_text(encoding="utf-8"))
    for column in ("file", "thickness to enter", "settings made on", "focus on", "passes", "air assist", "backing", "side up"):
        assert column in header
    col = {name: header.index(name) for name in header}
    files = [row[col["file"]].strip("`").removeprefix("cut/") for row in rows]
    assert sorted(files) == sorted(p.name for p in registered(out / "cut"))
    jobs = dict(zip(files, rows, strict=True))
    assert files[0] == "fixture.dxf" and files[-2] == "release.dxf"
    assert "never cut" in " ".join(jobs["laminate.dxf"])
    csv_rows = settings(out / "cut")
    for file, row in jobs.items():
        if file == "laminate.dxf":
            continue
        mine = [r for r in csv_rows if r["file"] == file]
        pens = row[col["pens, in the order they run"]]
        assert [p.split()[-1] for p in pens.split(" → ")] == [r["process"] for r in mine], file
        assert row[col["passes"]] == ", ".join(f"{r['process']} {r['passes']}" for r in mine)
        assert "PLS6MW" in row[col["settings made on"]] and "lens" in row[col["settings made on"]]
    for index, layer in enumerate(design.layers, start=1):
        row = jobs[f"{index:02d}_{layer.name}.dxf"]
        assert "never mirrored" in row[col["side up"]]


def _backing_mm(cell: str) -> float:
    """The backing's thickness as the job table states it ('... (about 0.1 mm) ...'); the bed itself is 0."""
    if cell.startswith("the laser bed"):
        return 0.0
    (value,) = re.findall(r"\(about ([0-9.]+) mm\)", cell)
    return float(value)


@pytest.mark.parametrize("key", KEYS)
def test_thickness_to_enter_is_the_height_of_the_material_top_above_the_bed(key, folders):
    """Every job's thickness to enter (and its rows' focus_height_mm in cut_settings) is the
    fixture plate + the backing the row names + the material: the fixture job the plate alone."""
    out = folders(key)
    design = design_for(key)
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    header, rows = job_rows(sheet)
    col = {name: header.index(name) for name in header}
    plate = design.fixtures.plate.thickness_mm
    stack = sum(layer.total_thickness_mm for layer in design.layers)
    material = {"fixture.dxf": plate, "release.dxf": stack}
    for index, layer in enumerate(design.layers, start=1):
        liner = design.material_of(layer).liner_of_adhesive() if layer.role == "adhesive" else None
        liners = liner.count * liner.thickness_mm if liner else 0.0
        material[f"{index:02d}_{layer.name}.dxf"] = layer.total_thickness_mm + liners
    csv_rows = settings(out / "cut")
    seen = set()
    for row in rows:
        file = row[col["file"]].strip("`").removeprefix("cut/")
        if file == "laminate.dxf":
            continue
        expected = (0.0 if file == "fixture.dxf" else plate) + _backing_mm(row[col["backing"]]) + material[file]
        assert row[col["thickness to enter"]] == f"{expected:.3f} mm", file
        assert all(float(r["focus_height_mm"]) == pytest.approx(expected, abs=1e-6) for r in csv_rows if r["file"] == file)
        seen.add(file)
    assert seen == set(material)
    assert "plus the backing sheet on it" in sheet and "for the fixture job, the plate alone" in sheet
    document = json.loads((out / "cut" / "cut_settings.json").read_text(encoding="utf-8"))
    assert all(r["focus_height_mm"] is not None for r in document["settings"] if r["file"] != "coupon.dxf")


def test_the_thesis_stack_is_about_half_a_millimetre_at_release(folders):
    header, rows = job_rows((folders("manipulator_3dof") / "fabrication.md").read_text(encoding="utf-8"))
    release = next(row for row in rows if "release.dxf" in row[1])
    # 0.534 mm of stack on 0.1 mm of paper on the 3 mm plate
    assert release[header.index("thickness to enter")] == "3.634 mm"


@pytest.mark.parametrize("key", SHIPPED)
def test_assembly_order_is_stack_release_sensors_tubes(key, folders):
    sheet = (folders(key) / "fabrication.md").read_text(encoding="utf-8")
    steps = sheet[sheet.index("## Steps"):]
    order = [steps.index(f"**{word}") for word in ("Fixture", "Pouch sheets", "Stack", "Release", "Sensors", "Tubes")]
    assert order == sorted(order)
    assert "LightBurn" in sheet and "C01" in sheet and "Output off" in sheet and "SKIP" in sheet
