"""``outline.file``: an outline read from a DXF layer (ezdxf) or an SVG layer (svgelements), in
mm from the file's own units; every refusal names the file's field and line."""

from __future__ import annotations

import math
from pathlib import Path

import ezdxf
import pytest
import yaml
from shapely.geometry import Polygon

from laminate.design.errors import DesignError
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

JOINT = {"name": "hinge", "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 9}}


def design(tmp_path: Path, file: dict, scale: float = 1.0) -> Path:
    """A two-link design whose outline (drawn 80 x 36 mm at ``scale`` mm per unit) is ``file``."""
    data = {"name": "from_file", "linkage": {"outline": {
        "file": file,
        "links": [{"name": "base", "at_mm": [10, 18]}, {"name": "flap", "at_mm": [70, 18]}],
        "base": "base",
        "joints": [{**JOINT, "axis": {"from_mm": [40, 0], "to_mm": [40, 36]}}],
    }}}
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def dxf(tmp_path: Path, insunits: int, unit_mm: float, name: str = "o.dxf", layer: str = "CUT", loops: int = 1) -> Path:
    """An 80 x 36 mm outline with a 10 mm radius arc at one corner, drawn as loose lines and an arc."""
    doc = ezdxf.new(setup=False)
    doc.header["$INSUNITS"] = insunits
    msp = doc.modelspace()
    s = 1.0 / unit_mm
    for k in range(loops):
        dx = k * 200.0
        for a, b in [((0, 0), (70, 0)), ((80, 10), (80, 36)), ((80, 36), (0, 36)), ((0, 36), (0, 0))]:
            msp.add_line(((a[0] + dx) * s, a[1] * s), ((b[0] + dx) * s, b[1] * s), dxfattribs={"layer": layer})
        msp.add_arc(((70 + dx) * s, 10 * s), 10 * s, -90, 0, dxfattribs={"layer": layer})
    msp.add_text("notes", dxfattribs={"layer": layer})
    path = tmp_path / name
    doc.saveas(path)
    return path


AREA_MM2 = 80 * 36 - 100 + math.pi * 100 / 4  # the arc rounds one corner off


@pytest.mark.parametrize(("insunits", "unit_mm"), [(4, 1.0), (1, 25.4), (5, 10.0)])
def test_a_dxf_outline_is_read_in_mm_from_its_insunits(tmp_path, insunits, unit_mm):
    dxf(tmp_path, insunits, unit_mm)
    path = design(tmp_path, {"path": "o.dxf", "layer": "CUT"})
    laminate = build_laminate(load_design(path))
    assert laminate.linkage.outline.area == pytest.approx(AREA_MM2, rel=1e-3)
    assert laminate.linkage.outline.bounds == pytest.approx((0, 0, 80, 36), abs=1e-6)
    assert {link.name for link in laminate.linkage.links} == {"base", "flap"}


def errors(path: Path) -> list[str]:
    with pytest.raises(DesignError) as caught:
        load_design(path)
    return [p.render(str(path)) for p in caught.value.problems]


def test_a_unitless_dxf_needs_units_and_contradicting_units_are_refused(tmp_path):
    dxf(tmp_path, 0, 1.0)
    [error] = errors(design(tmp_path, {"path": "o.dxf", "layer": "CUT"}))
    assert ": linkage.outline.file.units: o.dxf does not say its units ($INSUNITS 0); give units (mm, cm, m or in)" in error
    given = load_design(design(tmp_path, {"path": "o.dxf", "layer": "CUT", "units": "mm"})).linkage.outline
    assert given is not None and Polygon(given.points_mm).area == pytest.approx(AREA_MM2, rel=1e-3)
    dxf(tmp_path, 1, 25.4)
    [error] = errors(design(tmp_path, {"path": "o.dxf", "layer": "CUT", "units": "mm"}))
    assert "o.dxf is drawn in in ($INSUNITS 1) but units says mm; remove units" in error


def test_a_missing_layer_lists_the_files_layers_at_the_layer_line(tmp_path):
    dxf(tmp_path, 4, 1.0)
    path = design(tmp_path, {"path": "o.dxf", "layer": "OUTLINE"})
    [error] = errors(path)
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1) if "layer: OUTLINE" in text)
    assert error == f"{path}:{line}: linkage.outline.file.layer: o.dxf has nothing on layer 'OUTLINE'; its layers: CUT"


def test_two_loops_a_missing_file_and_another_format_are_refused(tmp_path):
    dxf(tmp_path, 4, 1.0, loops=2)
    assert "holds 2 separate outlines" in errors(design(tmp_path, {"path": "o.dxf", "layer": "CUT"}))[0]
    assert "outline file gone.dxf not found" in errors(design(tmp_path, {"path": "gone.dxf", "layer": "CUT"}))[0]
    (tmp_path / "o.png").write_bytes(b"\x89PNG")
    assert "a .dxf or .svg file is read, not .png" in errors(design(tmp_path, {"path": "o.png", "layer": "CUT"}))[0]
    (tmp_path / "bad.dxf").write_text("not a dxf")
    [error] = errors(design(tmp_path, {"path": "bad.dxf", "layer": "x"}))
    assert "linkage.outline.file.path: cannot read bad.dxf as DXF" in error


def test_points_and_file_together_are_refused(tmp_path):
    path = design(tmp_path, {"path": "o.dxf", "layer": "CUT"})
    data = yaml.safe_load(path.read_text())
    data["linkage"]["outline"]["points_mm"] = [[0, 0], [1, 0], [1, 1]]
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert "linkage.outline.file: give points_mm or file, not both" in errors(path)[0]


SVG = """<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"
     width="{width}" height="{height}" viewBox="0 0 200 100">
  <g inkscape:groupmode="layer" inkscape:label="notes" id="layer2"><rect x="0" y="0" width="5" height="5"/></g>
  <g inkscape:groupmode="layer" inkscape:label="outline" id="layer1" transform="translate(10, 20)">
    <path d="M 0 0 H 140 A 20 20 0 0 1 160 20 V 72 H 0 Z"/>
  </g>
</svg>
"""


def test_an_inkscape_layer_is_read_through_its_viewbox_and_transform_y_up(tmp_path):
    # 100 mm wide for a 200 unit viewBox: 0.5 mm per unit; the path's box 160 x 72 units
    (tmp_path / "o.svg").write_text(SVG.format(width="100mm", height="50mm"))
    given = load_design(design(tmp_path, {"path": "o.svg", "layer": "outline"})).linkage.outline
    assert given is not None
    outline = Polygon(given.points_mm)
    assert outline.bounds == pytest.approx((5.0, 50 - (20 + 72) * 0.5, 85.0, 50 - 20 * 0.5), abs=1e-3)
    assert outline.area == pytest.approx((160 * 72 - 400 + math.pi * 400 / 4) * 0.25, rel=1e-3)
    # the rounded corner is at the top right as the page shows it (y up)
    assert outline.contains(Polygon([(84.9, 14.1), (84.9, 14.2), (84.8, 14.2)]))
    assert not outline.covers(Polygon([(84.9, 39.9), (84.9, 39.8), (84.8, 39.8)]))


def test_an_svg_in_pixels_needs_units_px(tmp_path):
    (tmp_path / "o.svg").write_text(SVG.format(width="200", height="100"))
    [error] = errors(design(tmp_path, {"path": "o.svg", "layer": "outline"}))
    assert "linkage.outline.file.units: o.svg is sized 200 (no absolute unit)" in error
    given = load_design(design(tmp_path, {"path": "o.svg", "layer": "outline", "units": "px"})).linkage.outline
    assert given is not None
    outline = Polygon(given.points_mm)
    assert outline.bounds[2] - outline.bounds[0] == pytest.approx(160 * 25.4 / 96, abs=1e-3)
    [error] = errors(design(tmp_path, {"path": "o.svg", "layer": "nope", "units": "px"}))
    assert "o.svg has no layer or group 'nope'; its layers and groups: notes, outline" in error
