"""The cut files and laser settings of a build, read back with ezdxf and csv."""

from __future__ import annotations

import csv
import json
from collections import Counter
from pathlib import Path
from typing import cast

import ezdxf
import pytest
import shapely
from ezdxf.entities import LWPolyline
from shapely.geometry import LineString, Point, Polygon

from conftest import SHIPPED, laminate_for
from export.files import COUPON_FILE
from export.pens import PROCESS_ORDER, PROCESS_PENS, REGISTRATION_PEN
from laminate.design.stack import PathProcess
from laminate.layout.layers.paths import RELEASE_LAYER, Circle
from laminate.layout.layers.registration import FIXTURE_LAYER, REGISTRATION_LAYER

INSUNITS_MM = 4  # DXF $INSUNITS code for millimetres
COORD_TOL_MM = 1e-5  # the files round coordinates to 1e-6 mm
CUT_PROCESSES = ("cut", "cut_bond", "film_cut", "bridge_cut")
OPEN_KINDS = ("seal", "bridge", "release_open")  # paths drawn as open polylines


def dxf_files(laminate) -> dict[str, tuple[str | None, list]]:
    """file name -> (the laminate layer it holds, or None for laminate.dxf; its paths)."""
    files = {
        f"{index:02d}_{layer.name}.dxf": (layer.name, list(laminate.paths_of(layer.name)))
        for index, layer in enumerate(laminate.layers, start=1)
    }
    files["release.dxf"] = (RELEASE_LAYER, list(laminate.paths_of(RELEASE_LAYER)))
    files["fixture.dxf"] = (FIXTURE_LAYER, list(laminate.paths_of(FIXTURE_LAYER)))
    files["laminate.dxf"] = (None, list(laminate.paths))
    return files


def fired(doc) -> list:
    """The entities that fire: everything but the registration layer."""
    return [e for e in doc.modelspace() if e.dxf.layer != REGISTRATION_LAYER]


def entity_shape(entity):
    if entity.dxftype() == "CIRCLE":
        return Point(entity.dxf.center.x, entity.dxf.center.y).buffer(entity.dxf.radius, quad_segs=32)
    points = [(x, y) for x, y in entity.get_points("xy")]
    return Polygon(points) if entity.closed else LineString(points)


def path_shape(path):
    shape = path.shape
    if isinstance(shape, Circle):
        return Point(shape.centre).buffer(shape.radius_mm, quad_segs=32)
    return Polygon(shape) if shape.is_ring else LineString(shape)


def dxf_layer_name(file_layer: str | None, path) -> str:
    return path.process if file_layer is not None else f"{path.layer}_{path.process}"


@pytest.fixture(params=SHIPPED)
def shipped(request, shipped_builds):
    """(laminate, cut folder) of one shipped design."""
    return laminate_for(request.param), shipped_builds[request.param] / "cut"


def test_every_cut_file_is_written(shipped):
    laminate, cut = shipped
    expected = set(dxf_files(laminate)) | {"cut_settings.csv", "cut_settings.json", COUPON_FILE}
    assert {p.name for p in cut.iterdir()} == expected


def test_cut_files_read_back_in_millimetres_and_audit_clean(shipped):
    laminate, cut = shipped
    for name in dxf_files(laminate):
        doc = ezdxf.readfile(cut / name)
        assert doc.header["$INSUNITS"] == INSUNITS_MM, name
        auditor = doc.audit()
        assert not auditor.has_errors, (name, [str(e) for e in auditor.errors])
        assert not auditor.has_fixes, (name, [str(f) for f in auditor.fixes])


def test_only_closed_polylines_and_circles_but_for_open_paths(shipped):
    laminate, cut = shipped
    for name, (file_layer, paths) in dxf_files(laminate).items():
        entities = list(ezdxf.readfile(cut / name).modelspace())
        assert entities, name
        assert {e.dxftype() for e in entities} <= {"LWPOLYLINE", "CIRCLE"}, name
        open_layers = {dxf_layer_name(file_layer, p) for p in paths if p.kind in OPEN_KINDS}
        for e in entities:
            if not isinstance(e, LWPolyline):
                continue
            assert len(e) >= 2
            if e.closed:
                assert len(e) >= 3 and Polygon(list(e.get_points("xy"))).is_valid, name
            else:
                assert e.dxf.layer in open_layers, (name, e.dxf.layer)
                assert LineString(list(e.get_points("xy"))).is_simple, name


def test_layer_names_pens_and_hairlines(shipped):
    laminate, cut = shipped
    for name, (file_layer, paths) in dxf_files(laminate).items():
        doc = ezdxf.readfile(cut / name)
        entities = fired(doc)
        expected_layers = {dxf_layer_name(file_layer, p) for p in paths}
        assert {e.dxf.layer for e in entities} == expected_layers, name
        process_of = {dxf_layer_name(file_layer, p): p.process for p in paths}
        for e in entities:
            pen = PROCESS_PENS[process_of[e.dxf.layer]]
            assert e.dxf.color == pen.aci, (name, e.dxf.layer)
            assert e.dxf.hasattr("true_color"), (name, e.dxf.layer)
            assert e.dxf.true_color == pen.true_color, (name, e.dxf.layer)
            assert ezdxf.colors.int2rgb(e.dxf.true_color) == pen.rgb
            assert e.dxf.lineweight == 0, (name, "hairline")
        for layer_name in expected_layers:
            table = doc.layers.get(layer_name)
            pen = PROCESS_PENS[process_of[layer_name]]
            assert table.color == pen.aci and table.rgb is not None and tuple(table.rgb) == pen.rgb
            assert table.dxf.lineweight == 0 and table.dxf.plot == 1
        # the registration layer: not plotted, in a pen no process fires
        registration = doc.layers.get(REGISTRATION_LAYER)
        assert registration.rgb is not None
        assert registration.dxf.plot == 0 and tuple(registration.rgb) == REGISTRATION_PEN.rgb
        assert REGISTRATION_PEN.rgb not in {pen.rgb for pen in PROCESS_PENS.values()}


def test_no_entity_is_drawn_twice(shipped):
    laminate, cut = shipped
    for name in dxf_files(laminate):
        keys = []
        for e in ezdxf.readfile(cut / name).modelspace():
            shape = shapely.set_precision(shapely.normalize(entity_shape(e)), COORD_TOL_MM)
            keys.append((e.dxf.layer, e.dxftype(), shape.wkb))
        duplicated = [k[:2] for k, n in Counter(keys).items() if n > 1]
        assert not duplicated, (name, duplicated)


def test_geometry_round_trips(shipped):
    """Every laminate path is in its file, once, where the laminate put it, and nothing else is."""
    laminate, cut = shipped
    for name, (file_layer, paths) in dxf_files(laminate).items():
        entities = fired(ezdxf.readfile(cut / name))
        assert len(entities) == len(paths), name
        unmatched = list(paths)
        for e in entities:
            shape = entity_shape(e)
            kind = "CIRCLE" if e.dxftype() == "CIRCLE" else "LWPOLYLINE"
            match = next(
                (
                    p for p in unmatched
                    if dxf_layer_name(file_layer, p) == e.dxf.layer
                    and (kind == "CIRCLE") == isinstance(p.shape, Circle)
                    and type(shape) is type(path_shape(p))
                    and shape.hausdorff_distance(path_shape(p)) < COORD_TOL_MM
                ),
                None,
            )
            assert match is not None, (name, e.dxf.layer, kind)
            unmatched.remove(match)
        assert not unmatched


def test_marks_then_bonds_then_cuts_inside_out_sheet_last(shipped):
    laminate, cut = shipped
    for name, (file_layer, paths) in dxf_files(laminate).items():
        entities = fired(ezdxf.readfile(cut / name))
        process_of = {dxf_layer_name(file_layer, p): p.process for p in paths}
        order = [PROCESS_ORDER.index(process_of[e.dxf.layer]) for e in entities]
        assert order == sorted(order), name
        if file_layer not in (None, RELEASE_LAYER, FIXTURE_LAYER):
            last = entity_shape(entities[-1]).buffer(COORD_TOL_MM)
            assert all(last.covers(entity_shape(e)) for e in entities), f"{name}: the sheet outline is cut last"
        shapes = [(process_of[e.dxf.layer], entity_shape(e)) for e in entities]
        for i, (process_i, outer) in enumerate(shapes):
            if process_i not in CUT_PROCESSES:
                continue
            if not isinstance(outer, Polygon):
                continue  # an open cut encloses nothing
            for process_j, inner in shapes[i + 1:]:
                # a piece cut free before what lies inside it is cut would move
                if process_j in CUT_PROCESSES and file_layer is not None:
                    assert not outer.buffer(-COORD_TOL_MM).contains(inner), f"{name}: cut out of order"


# --- laser settings --------------------------------------------------------------------------


def read_settings(cut: Path) -> list[dict[str, str]]:
    with open(cut / "cut_settings.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_settings_match_the_stack_and_table_1(shipped):
    laminate, cut = shipped
    design = laminate.design
    rows = read_settings(cut)
    layers = {layer.name: layer for layer in laminate.layers}
    table_1 = {
        ("fr4", "cut"): (40.0, 5.0, 1000),
        ("silicone_adhesive", "cut"): (50.0, 60.0, 1000),
        ("tpu", "cut_bond"): (80.0, 100.0, 500),
        ("tpu", "bond"): (60.0, 80.0, 500),
    }
    seen_table_1 = set()
    for row in rows:
        process = cast(PathProcess, row["process"])  # a CSV cell: a KeyError below if no process
        pen = PROCESS_PENS[process]
        if row["file"] == COUPON_FILE:  # the test coupon's rows: see tests/test_ports.py
            continue
        assert (row["colour"], row["rgb"], int(row["aci"])) == (pen.name, ",".join(map(str, pen.rgb)), pen.aci)
        got = (float(row["power_pct"]), float(row["speed_pct"]), int(row["ppi"]), int(row["passes"]))
        if row["layer"] == RELEASE_LAYER:
            # from Table 1: the films by the TPU cut-and-bond, a pass per pouch sheet and one for
            # the adhesive edge; the bridges by the FR4 cut with a second pass
            assert row["file"] == "release.dxf"
            expected = {"film_cut": (80.0, 100.0, 500, 3), "bridge_cut": (40.0, 5.0, 1000, 2)}
            assert got == expected[process], process
            assert row["source"].startswith("derived from thesis Table 1")
            continue
        if row["layer"] == FIXTURE_LAYER:
            plate = design.fixtures.plate.material
            setting = design.material_library[plate].laser[process]
            assert row["file"] == "fixture.dxf" and row["material"] == plate and process in ("cut", "mark")
            assert got == (setting.power_pct, setting.speed_pct, setting.ppi, setting.passes)
            continue
        layer = layers[row["layer"]]
        material = design.material_of(layer)
        setting = material.laser[process]
        assert row["material"] == layer.material
        assert got == (setting.power_pct, setting.speed_pct, setting.ppi, setting.passes), (row["layer"], process)
        assert float(row["kerf_mm"]) == material.kerf_mm
        # a weld width exactly for the processes that weld
        assert (row["bond_width_mm"] != "") == (process in ("bond", "cut_bond")), (row["layer"], process)
        if (layer.material, process) in table_1:
            assert got[:3] == table_1[(layer.material, process)]
            seen_table_1.add((layer.material, process))
    assert seen_table_1 == set(table_1), "every Table 1 row is used by the thesis stack"


def test_settings_rows_are_exactly_the_pens_each_file_uses(shipped):
    laminate, cut = shipped
    rows = [row for row in read_settings(cut) if row["file"] != COUPON_FILE]  # the coupon: tests/test_ports.py
    from_csv = {(row["file"], row["process"]) for row in rows}
    assert len(from_csv) == len(rows), "one row per file and process"
    from_dxf = set()
    for name, (file_layer, _) in dxf_files(laminate).items():
        if file_layer is None:
            continue
        from_dxf |= {(name, e.dxf.layer) for e in fired(ezdxf.readfile(cut / name))}
    assert from_csv == from_dxf
    assert REGISTRATION_PEN.name not in {row["colour"] for row in rows}, "the registration layer never gets a setting"


def test_settings_json_matches_csv(shipped):
    laminate, cut = shipped
    document = json.loads((cut / "cut_settings.json").read_text(encoding="utf-8"))
    rows = read_settings(cut)
    assert len(document["settings"]) == len(rows)
    for entry, row in zip(document["settings"], rows, strict=True):
        assert {k: "" if v is None else str(v) for k, v in entry.items()} == row
    assert document["stamp"]["design"] == laminate.design.name
    assert document["stamp"]["design_sha256"] == laminate.design.content_hash
