"""Pouches are sealed at the size the design asks for: read back from each pouch layer's DXF,
the region inside every pouch's bond ring, less half a weld on each side (the weld is centred on
its path, its width read from cut_settings.csv), is the pouch's ``length_mm`` x ``width_mm`` to
within 1 %, and so is the pouch the joint physics models, on the shipped designs and on
generated ones."""

from __future__ import annotations

import csv
import random
from pathlib import Path
from typing import cast

import ezdxf
import pytest
from ezdxf.entities import LWPolyline
from shapely.geometry import Polygon

from conftest import SHIPPED, laminate_for
from export.dxf import write_cut_files
from export.settings import write_settings
from laminate.design.spec import design_from_data
from laminate.joint_physics import joint_geometry
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate, face_of_layer
from random_designs import FAMILIES, random_design_data

AREA_TOL = 0.01  # the 1 %
# Opening radius that parts a pouch from its channel (passages here are at most 1.1 mm) and
# keeps it whole (pouches are at least 6 mm across), mm.
OPENING_MM = 1.0


def _bond_widths(cut: Path) -> dict[str, float]:
    """file -> the weld width its bond process makes, from cut_settings.csv."""
    with open(cut / "cut_settings.csv", newline="") as handle:
        return {row["file"]: float(row["bond_width_mm"]) for row in csv.DictReader(handle) if row["process"] == "bond"}


def sealed_regions(path: Path, weld_mm: float) -> list[Polygon]:
    """Every closed bond ring of a pouch layer's file, shrunk by half the weld and opened so that
    only the pieces wider than a channel's passage are left (pouches; mouths and pads)."""
    out = []
    for entity in (cast(LWPolyline, e) for e in ezdxf.readfile(path).modelspace().query("LWPOLYLINE")):
        if entity.dxf.layer != "bond" or not entity.closed:
            continue
        inside = Polygon(list(entity.get_points("xy"))).buffer(-weld_mm / 2.0, join_style="mitre")
        opened = inside.buffer(-OPENING_MM, join_style="mitre").buffer(OPENING_MM, join_style="mitre")
        out += [g for g in getattr(opened, "geoms", [opened]) if isinstance(g, Polygon) and not g.is_empty]
    return out


def check_sealed_sizes(laminate: Laminate, out: Path) -> int:
    """Write the cut files, read every pouch layer's back and compare each pouch's sealed
    interior with its spec. Returns the number of pouches checked."""
    write_cut_files(laminate, out)
    write_settings(laminate, out)
    cut = out / "cut"
    welds = _bond_widths(cut)
    checked = 0
    for index, layer in enumerate(laminate.layers, start=1):
        if layer.role != "pouch":
            continue
        name = f"{index:02d}_{layer.name}.dxf"
        regions = sealed_regions(cut / name, welds[name])
        face = face_of_layer(laminate.design, layer.name)
        for joint in laminate.linkage.joints:
            spec = joint.spec.pouch
            modelled = getattr(joint_geometry(laminate.design, joint.spec), face)
            assert modelled.length_m * modelled.width_m * 1e6 == pytest.approx(spec.length_mm * spec.width_mm)
            # the piece over this joint's pouch (the layout only says where to look)
            inside = laminate.layouts[joint.name].pouch_interior.representative_point()
            (piece,) = [r for r in regions if r.covers(inside)]
            assert piece.area == pytest.approx(spec.length_mm * spec.width_mm, rel=AREA_TOL), (name, joint.name, face)
            checked += 1
    return checked


@pytest.mark.parametrize("key", SHIPPED)
def test_the_shipped_pouches_are_sealed_at_length_by_width(key, tmp_path):
    laminate = laminate_for(key)
    assert check_sealed_sizes(laminate, tmp_path) == 2 * len(laminate.linkage.joints)


@pytest.mark.parametrize("family", FAMILIES)
def test_generated_pouches_are_sealed_at_length_by_width(family, tmp_path):
    for seed in range(3):
        data = random_design_data(random.Random(7100 + seed), family)
        laminate = build_laminate(design_from_data(data, f"<{data['name']}>"))
        assert check_sealed_sizes(laminate, tmp_path / f"{family}{seed}") == 2 * len(laminate.linkage.joints)
