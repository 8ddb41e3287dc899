"""The gallery in designs/: each design checks with every design rule passing, builds without a
warning into cut files ezdxf reads, and simulates."""

from __future__ import annotations

import json

import ezdxf
import pytest
from shapely.geometry import Polygon
from typer.testing import CliRunner

from conftest import DESIGNS, GALLERY, SHIPPED
from laminate.app.cli import app
from laminate.design.spec import load_design
from laminate.design.yamlio import load_yaml
from laminate.layout.build import build_laminate

runner = CliRunner()


def test_every_design_in_designs_is_tested():
    assert {p.stem for p in DESIGNS.glob("*.yaml")} == set(SHIPPED) | set(GALLERY)


@pytest.mark.parametrize("name", GALLERY)
def test_gallery_design_passes_every_design_rule(name):
    result = runner.invoke(app, ["check", str(DESIGNS / f"{name}.yaml"), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["ok"]
    assert {r["status"] for r in report["rules"]} == {"pass"}, [r for r in report["rules"] if r["status"] != "pass"]


@pytest.mark.parametrize("name", GALLERY)
def test_gallery_design_builds_without_warnings_and_simulates(name, tmp_path):
    built = runner.invoke(app, ["build", str(DESIGNS / f"{name}.yaml"), "-o", str(tmp_path / "out")])
    assert built.exit_code == 0, built.output
    assert "warning" not in built.output.lower()
    for dxf in sorted((tmp_path / "out" / "cut").glob("*.dxf")):
        assert len(ezdxf.readfile(dxf).modelspace()) > 0, dxf.name
    assert (tmp_path / "out" / "preview.png").stat().st_size > 0
    simulated = runner.invoke(app, ["simulate", str(DESIGNS / f"{name}.yaml"), "--duration", "1", "-o", str(tmp_path / "sim")])
    assert simulated.exit_code == 0, simulated.output


def test_gripper_is_twenty_lines_of_yaml_with_branches():
    path = DESIGNS / "gripper_2finger.yaml"
    assert len(path.read_text().splitlines()) <= 20
    data, _ = load_yaml(path)
    assert data["linkage"]["chain"]["branches"][0]["mirror"] is True
    laminate = build_laminate(load_design(path))
    assert sorted(j.name for j in laminate.linkage.joints) == ["knuckle", "knuckle_m", "tip", "tip_m"]
    assert {j.parent for j in laminate.linkage.joints} == {"palm", "proximal", "proximal_m"}


def test_paddle_outline_is_the_shipped_dxf_layer():
    design = load_design(DESIGNS / "paddle_2dof_dxf.yaml")
    doc = ezdxf.readfile(DESIGNS / "paddle_2dof_outline.dxf")
    assert doc.header["$INSUNITS"] == 4  # mm
    assert design.linkage.outline is not None
    outline = Polygon(design.linkage.outline.points_mm)
    # three lines and a half circle of radius 20 mm: a 120 x 40 mm rectangle and half a disc
    exact = 120 * 40 + 3.141592653589793 * 20**2 / 2
    assert outline.area == pytest.approx(exact, rel=1e-3)
    assert outline.bounds == pytest.approx((0.0, 0.0, 140.0, 40.0), abs=1e-3)
