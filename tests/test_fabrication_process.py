"""The process the files and the sheet prescribe, read back from the written files with ezdxf and
shapely and from ``fabrication.md``: no sealing cut crosses an edge mouth and the sheet says how
each is opened; the liners follow from the adhesive's liner form (mirrored files for a
single-lined sheet, which pin on all four holes turned over); no bare adhesive faces the plate;
the fixture, barbs and sensor-less designs are worded as they are built."""

from __future__ import annotations

import copy
import random
import re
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
from shapely.ops import substring

from conftest import DESIGNS, SHIPPED
from export.dxf import write_cut_files
from export.fabrication import write_fabrication_sheet
from export.settings import write_settings
from invariants import closed_film_cut
from laminate.design.errors import DesignError
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate, face_of_layer
from random_designs import random_design_data

TOL_MM = 1e-5
SEALING = ("film_cut", "cut_bond", "bond")


def _build(data: dict, folder: Path) -> tuple[Laminate, Path]:
    laminate = build_laminate(design_from_data(data))
    for step in (write_cut_files, write_settings, write_fabrication_sheet):
        step(laminate, folder)
    return laminate, folder


def _data(name: str) -> dict:
    return yaml.safe_load((DESIGNS / f"{name}.yaml").read_text(encoding="utf-8"))


def _lines(path: Path, layer: str) -> list[LineString]:
    """Every polyline on ``layer`` as a line (closed ones closed)."""
    out = []
    for e in ezdxf.readfile(path).modelspace():
        if e.dxf.layer == layer and isinstance(e, LWPolyline):
            points = list(e.get_points("xy"))
            out.append(LineString(points + points[:1] if e.closed else points))
    return out


def _circles(path: Path, layer: str) -> list[tuple[float, float, float]]:
    return sorted((e.dxf.center.x, e.dxf.center.y, e.dxf.radius) for e in ezdxf.readfile(path).modelspace()
                  if e.dxf.layer == layer and e.dxftype() == "CIRCLE")


def _weld(laminate: Laminate) -> float:
    return max(laminate.design.material_of(s).weld_width_mm("bond") for s in laminate.layers if s.role == "pouch")


def _passages(laminate: Laminate) -> list[tuple[str, LineString, Polygon]]:
    """(face, the open passage across the mouth at the part edge, the mouth) of every edge mouth:
    the mouth's crossing of the outline less half a weld at each end (between the welds' inner edges)."""
    outline = laminate.linkage.outline
    out = []
    for channel in laminate.channels:
        if outline.covers(channel.port):
            continue
        crossing = outline.exterior.intersection(channel.port)
        (line,) = [g for g in shapely.get_parts(crossing) if g.length > TOL_MM]
        half = _weld(laminate) / 2.0
        out.append((channel.face, cast(LineString, substring(line, half, line.length - half)), channel.port))
    return out


def _edge_keys() -> list[tuple[str, dict]]:
    cases = [(name, _data(name)) for name in SHIPPED]
    for family in ("chain", "tree", "polygon"):
        data = random_design_data(random.Random(9121), family)
        data.setdefault("ports", {})["style"] = "edge"
        cases.append((f"{family}_9121", data))
    return cases


@pytest.fixture(scope="module")
def builds(tmp_path_factory) -> dict[str, tuple[Laminate, Path]]:
    root = tmp_path_factory.mktemp("process")
    return {key: _build(data, root / key) for key, data in _edge_keys()}


# --- mouths that open ------------------------------------------------------------------------


@pytest.mark.parametrize("key", [k for k, _ in _edge_keys()])
def test_no_sealing_pen_crosses_any_mouth(key, builds):
    """No film_cut, cut_bond or bond path, nor its melt, lies across any mouth's open passage, in
    the release or the mouth's own pouch file; the film cut keeps its gap of the mouth's full
    weld-to-weld width plus the named clearance and half its melt each side."""
    laminate, out = builds[key]
    cut = out / "cut"
    design = laminate.design
    passages = _passages(laminate)
    assert passages, "edge ports: every channel ends in a mouth past the outline"
    pouch_file = {face_of_layer(design, s.name): cut / f"{i:02d}_{s.name}.dxf"
                  for i, s in enumerate(laminate.layers, start=1) if s.role == "pouch"}
    release = cut / "release.dxf"
    melt = float(next(r for r in _settings_rows(cut) if r["process"] == "film_cut" and r["file"] == "release.dxf")
                 ["bond_width_mm"])
    films = _lines(release, "film_cut")
    clearance = design.fixtures.release.mouth_clearance_mm
    for face, passage, mouth in passages:
        for path, process in [(release, "film_cut"), *((pouch_file[face], p) for p in ("cut_bond", "bond"))]:
            for line in _lines(path, process):
                assert line.intersection(passage).length < TOL_MM and not line.crosses(passage), (path.name, process)
                width = melt if process == "film_cut" else _weld(laminate)
                assert line.buffer(width / 2.0).intersection(passage).length < 1e-4, (path.name, process, face)
        # the gap: the film cut's ends stand clear of the mouth's outer weld edges by the clearance and half the melt
        reach = _weld(laminate) / 2.0 + clearance + melt / 2.0
        assert min(f.distance(mouth) for f in films) == pytest.approx(reach, abs=1e-3) or \
            min(f.distance(mouth) for f in films) > reach
    # the gaps lie on the part edge where the mouths cross it, and nowhere else
    edge = closed_film_cut(films).exterior
    gaps = edge.difference(shapely.union_all(films).buffer(TOL_MM))
    mouths = shapely.union_all([m for _, _, m in passages]).buffer(_weld(laminate) / 2.0 + clearance + melt / 2.0 + 1e-3)
    assert all(mouths.covers(g) for g in shapely.get_parts(gaps) if g.length > TOL_MM)


def _settings_rows(cut: Path) -> list[dict[str, str]]:
    import csv

    with open(cut / "cut_settings.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _steps(sheet: str) -> list[str]:
    """The numbered steps of the sheet, in order."""
    body = sheet[sheet.index("## Steps"):sheet.index("## Ports")]
    return re.findall(r"^\d+\. (.*)$", body, re.M)


@pytest.mark.parametrize("key", [k for k, _ in _edge_keys()])
def test_the_sheet_opens_each_mouth_by_hand_after_the_release(key, builds):
    laminate, out = builds[key]
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    assert "release cut has opened" not in sheet and "opened by the release cut" not in sheet
    steps = _steps(sheet)
    titles = [re.match(r"\*\*([^*.]+)", s).group(1) for s in steps]  # type: ignore[union-attr]
    at = {t: i for i, t in enumerate(titles)}
    assert at["Release"] < at["Open the mouths"] < at["Tubes"] < at["Leak test"]
    opening = steps[at["Open the mouths"]]
    for words in ("scalpel", "along the part edge", "both pouch sheets", "not seal", "Flow check", "If it does not",
                  "one body"):
        assert words in opening, words
    # the gaps the release leaves, as the sheet gives them, are the film cut's gaps in the file
    stated = [float(v) for v in re.findall(r"mm, ([0-9.]+) mm", steps[at["Release"]])]
    films = _lines(out / "cut" / "release.dxf", "film_cut")
    edge = closed_film_cut(films).exterior
    gaps = [g.length for g in shapely.get_parts(edge.difference(shapely.union_all(films).buffer(TOL_MM))) if g.length > 1e-3]
    assert sorted(stated) == pytest.approx(sorted(gaps), abs=0.01)
    reach = re.search(r"Each gap ends ([0-9.]+) mm beyond", opening)
    weld, melt = _weld(laminate), 0.5
    assert reach and float(reach.group(1)) == pytest.approx(
        weld / 2 + laminate.design.fixtures.release.mouth_clearance_mm + melt / 2, abs=0.01)
    rated = laminate.design.rated_pressure_kpa
    test = steps[at["Leak test"]]
    pressure = float(re.search(r"bring it to ([0-9.]+) kPa", test).group(1))  # type: ignore[union-attr]
    assert 0 < pressure < rated


def test_a_barb_design_has_a_closed_release_and_no_mouths_to_open(tmp_path):
    laminate, out = _build({**_data("manipulator_3dof"), "ports": {"style": "barb"}}, tmp_path)
    cut = out / "cut"
    (film,) = _lines(cut / "release.dxf", "film_cut")
    assert film.is_ring
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    steps = _steps(sheet)
    assert not any(s.startswith("**Open the mouths") for s in steps)
    stack = next(s for s in steps if s.startswith("**Stack"))
    assert "Nothing goes in" not in stack and "clearance holes" in stack
    # the bottom barb stems stand into clearance holes the fixture cuts under them
    stems = [c for c in laminate.channels if c.face == "bottom"]
    kerf = float(next(r for r in _settings_rows(cut) if r["file"] == "fixture.dxf" and r["process"] == "cut")["kerf_mm"])
    holes = _circles(cut / "fixture.dxf", "cut")
    for c in stems:
        (hole,) = [h for h in holes if Point(h[:2]).distance(Point(c.port_centre)) < TOL_MM]
        assert hole[2] + kerf / 2 > laminate.design.ports.barb_od_mm / 2
    assert len(holes) == len(laminate.holes) + len(stems)


# --- liners ----------------------------------------------------------------------------------


def _mirror(geometry: BaseGeometry, axis: float) -> BaseGeometry:
    return affinity.scale(geometry, xfact=-1.0, yfact=1.0, origin=(axis, 0.0))


def test_a_single_lined_adhesive_is_cut_mirrored_and_pins_on_all_four_holes_turned_over(tmp_path):
    single = copy.deepcopy(_data("single_joint"))
    single["materials"] = {"silicone_adhesive": {"liner": {"form": "single"}}}
    laminate, out = _build(single, tmp_path / "single")
    _, plain = _build(_data("single_joint"), tmp_path / "double")
    cut = out / "cut"
    adhesive = [(i, s.name) for i, s in enumerate(laminate.layers, start=1) if s.role == "adhesive"]
    registration = _circles(cut / "fixture.dxf", "registration")
    (frame,) = _lines(cut / "fixture.dxf", "registration")
    minx, _, maxx, _ = frame.bounds
    axis = (minx + maxx) / 2.0
    for index, name in adhesive:
        mirrored = cut / f"{index:02d}_{name}_mirrored.dxf"
        assert mirrored.exists() and not (cut / f"{index:02d}_{name}.dxf").exists()
        # turned over about the frame's vertical centre line, the sheet is the double-lined layer's
        turned = shapely.union_all([Polygon(_mirror(line, axis).coords) for line in _lines(mirrored, "cut")])
        straight = shapely.union_all([Polygon(line.coords) for line in _lines(plain / "cut" / f"{index:02d}_{name}.dxf", "cut")])
        assert turned.symmetric_difference(straight).area < 1e-6
        # and its cut holes land on all four registration holes
        holes = sorted((round(2 * axis - x, 6), round(y, 6)) for x, y, _ in _circles(mirrored, "cut"))
        pins = sorted((round(x, 6), round(y, 6)) for x, y, _ in registration)
        assert len(holes) == len(pins) == 4
        assert [v for h in holes for v in h] == pytest.approx([v for p in pins for v in p], abs=TOL_MM)
        # which the file seen as drawn does not: the pattern is asymmetric, so a sheet left unturned will not pin
        as_drawn = {(round(x, 3), round(y, 3)) for x, y, _ in _circles(mirrored, "cut")}
        assert len(as_drawn & {(round(x, 3), round(y, 3)) for x, y, _ in registration}) < 4
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    assert "single-lined" in sheet and "turn it over left to right, adhesive down, liner up" in sheet
    assert "peel its lower liner" not in sheet
    double = (plain / "fabrication.md").read_text(encoding="utf-8")
    assert "peel its lower liner" in double and "_mirrored.dxf" not in double and "through-cut" in double


def test_a_liner_form_the_tool_does_not_know_is_refused_naming_the_field():
    data = copy.deepcopy(_data("single_joint"))
    data["materials"] = {"silicone_adhesive": {"liner": {"form": "triple"}}}
    with pytest.raises(DesignError, match=r"materials\.silicone_adhesive\.liner\.form"):
        design_from_data(data, "x.yaml")


# --- nothing bare on the plate ----------------------------------------------------------------


def _region(path: Path, process: str) -> BaseGeometry:
    """The part a layer file leaves (sheet less its cut-outs), nominal to within a kerf."""
    rings = sorted((Polygon(line.coords) for line in _lines(path, process)), key=lambda p: -p.area)
    removed: BaseGeometry = Polygon()
    for ring in rings[1:]:
        removed = removed.symmetric_difference(ring)
    return rings[0].difference(removed)


@pytest.mark.parametrize("key", SHIPPED)
def test_no_bare_adhesive_faces_the_plate_and_every_job_has_a_backing(key, builds):
    laminate, out = builds[key]
    cut = out / "cut"
    index = {s.name: i for i, s in enumerate(laminate.layers, start=1)}
    faces = {face_of_layer(laminate.design, s.name): s.name for s in laminate.layers if s.role == "pouch"}
    adhesive = {face_of_layer(laminate.design, s.name): s.name for s in laminate.layers if s.role == "adhesive"}
    for face in ("top", "bottom"):
        pouch = cut / f"{index[faces[face]]:02d}_{faces[face]}.dxf"
        glue = _region(cut / f"{index[adhesive[face]]:02d}_{adhesive[face]}.dxf", "cut")
        windows = [Polygon(line.coords) for line in _lines(pouch, "cut_bond")
                   if laminate.linkage.outline.covers(Polygon(line.coords))]
        assert windows
        covered = sum(glue.intersection(w).area / w.area for w in windows) / len(windows)
        # the bottom windows face the plate: no adhesive in them; the top's carry the sensors' adhesive
        assert covered < 0.01 if face == "bottom" else covered > 0.5, face  # the top: all but the gap it spans
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    lines = sheet[sheet.index("| # |"):].splitlines()
    table = "\n".join(lines[:next(i for i, line in enumerate(lines) if not line.startswith("|"))])
    for row in table.splitlines()[2:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        if cells[1] in ("`cut/fixture.dxf`", "`cut/laminate.dxf`"):
            continue
        assert "paper" in cells[9] or "card" in cells[9], cells[1]
    release = next(r for r in table.splitlines() if "release.dxf" in r)
    assert "pressed down over the pins" in release


def test_the_fr4_hole_cut_would_reach_the_plate_pin_hole_walls_so_it_runs_on_card(builds):
    """The numbers behind the FR4 job's backing: its alignment-hole cut burns out past the
    fixture's pin-hole wall, so the job lies on a sacrificial card, never the bare plate."""
    laminate, out = builds["manipulator_3dof"]
    cut = out / "cut"
    rows = _settings_rows(cut)
    fr4 = next(f"{i:02d}_{s.name}.dxf" for i, s in enumerate(laminate.layers, start=1) if s.role == "rigid")
    kerf = {r["file"]: float(r["kerf_mm"]) for r in rows if r["process"] == "cut"}
    burnt = _circles(cut / fr4, "cut")[0][2] + kerf[fr4] / 2
    wall = _circles(cut / "fixture.dxf", "cut")[0][2] + kerf["fixture.dxf"] / 2
    assert burnt > wall  # 1.625 mm against 1.5875 mm: the beam would fire ~0.04 mm into the wall
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    row = next(r for r in sheet.splitlines() if f"`cut/{fr4}`" in r and r.startswith("|"))
    assert "card" in row


# --- fixture, sensors ------------------------------------------------------------------------


def test_pins_go_in_from_above_and_their_length_is_stated(builds):
    laminate, out = builds["manipulator_3dof"]
    fixture = _steps((out / "fabrication.md").read_text(encoding="utf-8"))[0]
    found = re.search(r"by ([0-9/]+) in \(([0-9.]+) mm\) long, into its pin holes from above .* stand ([0-9.]+) mm proud",
                      fixture)
    assert found, fixture
    length, proud = float(found.group(2)), float(found.group(3))
    assert length - laminate.design.fixtures.plate.thickness_mm == pytest.approx(proud, abs=0.01)
    assert proud > 1.0 and "below" not in fixture


def test_a_design_without_sensors_says_so(tmp_path):
    data = {**_data("single_joint"), "sensor": {"faces": []}}
    _, out = _build(data, tmp_path)
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    assert "(0 in all)" not in sheet
    (sensors,) = [s for s in _steps(sheet) if s.startswith("**Sensors")]
    assert "None" in sensors and "sensor.faces" in sensors


@pytest.mark.parametrize("key", SHIPPED)
def test_the_fr4_marks_where_each_sensors_leads_leave_toward_its_parent_link(key, builds):
    laminate, out = builds[key]
    fr4 = next(f"{i:02d}_{s.name}.dxf" for i, s in enumerate(laminate.layers, start=1) if s.role == "rigid")
    marks = [Polygon(line.coords) for line in _lines(out / "cut" / fr4, "mark")]
    triangles = [m for m in marks if len(m.exterior.coords) == 4]
    pads = [m for m in marks if len(m.exterior.coords) > 4]
    assert len(triangles) == len(pads) == len(laminate.linkage.joints)
    for joint in laminate.linkage.joints:
        (pad,) = [p for p in pads if p.intersects(joint.gap)]
        (mark,) = [t for t in triangles if pad.contains(t)]
        parent, child = (laminate.linkage.link(n).polygon for n in (joint.parent, joint.child))
        assert parent.contains(mark) and not mark.intersects(child)
        # it points out of the pad, toward the parent: its apex is the vertex nearest the pad's edge
        apex, *base = sorted(mark.exterior.coords[:3], key=lambda p: pad.exterior.distance(Point(p)))
        middle = Point((base[0][0] + base[1][0]) / 2, (base[0][1] + base[1][1]) / 2)
        assert joint.gap.distance(Point(apex)) > joint.gap.distance(middle) + 0.5
    sensors = next(s for s in _steps((out / "fabrication.md").read_text(encoding="utf-8")) if s.startswith("**Sensors"))
    assert "triangle" in sensors and all(f"toward `{j.parent}`" in sensors for j in laminate.linkage.joints)


@pytest.mark.parametrize("at", [(0.0, 0.0), (0.0, 10.0), (20.0, 0.0), (40.0, 30.0), (0.0, 29.0), (1.0, 0.0)])
def test_the_film_cut_and_its_gaps_make_the_whole_outline_wherever_a_mouth_stands(at):
    """The film cut's pieces and its gaps tile the outline exactly, the gaps only round the
    mouths, wherever they stand on it (the ring's start and its corners included)."""
    from laminate.design.release_settings import FILM_CUT, release_kerfs_mm
    from laminate.layout.layers.release import film_cut_gaps, film_cut_lines, mouth_gap_zone

    design = build_laminate(design_from_data(_data("single_joint"))).design
    outline = shapely.box(0.0, 0.0, 40.0, 30.0)
    mouths = (shapely.box(at[0] - 1.5, at[1] - 1.5, at[0] + 1.5, at[1] + 1.5), shapely.box(10.0, 28.0, 13.0, 31.0))
    pieces, gaps = film_cut_lines(design, outline, mouths), film_cut_gaps(design, outline, mouths)
    ring = outline.buffer(release_kerfs_mm(design)[FILM_CUT] / 2.0, join_style="mitre").exterior
    assert ring.length == pytest.approx(sum(p.length for p in pieces) + sum(g.length for g in gaps), abs=1e-6)
    zones = shapely.union_all([mouth_gap_zone(design, m) for m in mouths])
    assert all(zones.buffer(1e-6).covers(g) for g in gaps)
    assert all(p.distance(m) > 0 for p in pieces for m in mouths)
    assert shapely.union_all([*pieces, *gaps]).buffer(1e-6).covers(ring)
