"""Kerf compensation: cut paths move half the kerf into the waste, bonds and marks stay put, and a
kerf of 0 gives the uncompensated geometry exactly."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml
from shapely.geometry import LinearRing, LineString, Polygon
from shapely.geometry.base import BaseGeometry

from invariants import closed_film_cut
from laminate.design.spec import design_from_data
from laminate.layout.base.shapes import rings
from laminate.layout.build import build_laminate
from laminate.layout.coupon import TEST_JOINT_PREFIX, build_coupon
from laminate.layout.layers.kerf import grow_kept, hole_radius, shrink_removed
from laminate.layout.layers.paths import RELEASE_LAYER, Circle, Laminate

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
KERFS_MM = {"fr4": 0.2, "tpu": 0.08, "silicone_adhesive": 0.16}
TOL_MM = 1e-6


def _data(name: str) -> dict:
    return yaml.safe_load((DESIGNS / f"{name}.yaml").read_text())


def _with_kerfs(data: dict, kerfs: dict[str, float]) -> dict:
    data = copy.deepcopy(data)
    data["materials"] = {material: {"kerf_mm": k} for material, k in kerfs.items()}
    return data


def _cut_region(laminate: Laminate, layer: str, kind: str) -> BaseGeometry:
    """The region the ``kind`` cut paths of ``layer`` enclose, holes as holes (even-odd)."""
    polys = [Polygon(p.shape) for p in laminate.paths_of(layer) if p.kind == kind and isinstance(p.shape, LinearRing)]
    region: BaseGeometry = shapely.Polygon()
    for poly in polys:
        region = region.symmetric_difference(poly)
    return region


def _edge_midpoints(region) -> np.ndarray:
    """The midpoint of every edge of every ring of ``region``."""
    out = []
    for ring in shapely.get_rings(shapely.get_parts(region)):
        coords = shapely.get_coordinates(ring)
        out.append((coords[:-1] + coords[1:]) / 2.0)
    return np.asarray(shapely.points(np.concatenate(out)))


@pytest.fixture(scope="module", params=["manipulator_3dof", "single_joint"])
def pair(request) -> tuple[Laminate, Laminate]:
    """(compensated, kerf 0) builds of a shipped design."""
    data = _data(request.param)
    return (
        build_laminate(design_from_data(_with_kerfs(data, KERFS_MM))),
        build_laminate(design_from_data(_with_kerfs(data, dict.fromkeys(KERFS_MM, 0.0)))),
    )


def test_kerf_zero_gives_the_nominal_geometry_exactly(pair):
    _, zero = pair
    assert all(zero.kerf_mm[name] == 0.0 for name in [layer.name for layer in zero.layers] + [RELEASE_LAYER])
    for layer in zero.layers:
        name = layer.name
        sheet = [p for p in zero.paths_of(name) if p.kind == "sheet"]
        assert len(sheet) == 1 and list(sheet[0].shape.coords) == list(rings(zero.sheet)[0].coords)
        for path in zero.paths_of(name):
            if isinstance(path.shape, Circle):
                assert (path.shape.centre, path.shape.radius_mm) in {(h.centre, h.radius_mm) for h in zero.holes}
        kinds = {"pouch": "window", "adhesive": "adhesive", "rigid": "moat"}
        cut = [p.shape for p in zero.paths_of(name) if p.kind == kinds[layer.role]]
        # the very rings of the nominal removed region, vertex for vertex (in normal order)
        normal = lambda rs: sorted(shapely.normalize(Polygon(r)).wkb for r in rs)  # noqa: E731
        assert normal(cut) == normal(rings(zero.removed[name]))
    # the film cut: pieces of the very ring of the outline, vertex for vertex between the ends
    # it stops short of the edge mouths at
    films = [p.shape for p in zero.paths_of(RELEASE_LAYER, "film_cut")]
    assert closed_film_cut(films).equals(zero.linkage.outline)
    vertices = set(rings(zero.linkage.outline)[0].coords)
    for film in films:
        assert set(film.coords[1:-1]) <= vertices
    for cut in zero.paths_of(RELEASE_LAYER, "bridge_cut"):
        assert cut.shape.distance(zero.linkage.outline.exterior) < TOL_MM


def test_compensated_and_nominal_builds_share_nominal_geometry_bonds_and_marks(pair):
    comp, zero = pair
    for layer in comp.layers:
        assert comp.removed[layer.name].equals(zero.removed[layer.name])
        assert comp.material[layer.name].equals(zero.material[layer.name])
        for process in ("bond", "mark"):
            assert ([p.shape.wkb for p in comp.paths_of(layer.name, process)]
                    == [p.shape.wkb for p in zero.paths_of(layer.name, process)])


def test_sheet_outline_grows_and_holes_shrink_by_half_the_kerf(pair):
    comp, _ = pair
    for layer in comp.layers:
        half = KERFS_MM[layer.material] / 2
        assert comp.kerf_mm[layer.name] == KERFS_MM[layer.material]
        sheet = Polygon(next(p for p in comp.paths_of(layer.name) if p.kind == "sheet").shape)
        minx, miny, maxx, maxy = comp.sheet.bounds
        assert sheet.bounds == pytest.approx((minx - half, miny - half, maxx + half, maxy + half), abs=TOL_MM)
        circles = [p.shape for p in comp.paths_of(layer.name) if isinstance(p.shape, Circle)]
        assert len(circles) == len(comp.holes)
        for hole in comp.holes:
            match = [c for c in circles if c.centre == hole.centre]
            assert len(match) == 1 and match[0].radius_mm == pytest.approx(hole.radius_mm - half, abs=TOL_MM)


def test_cut_regions_shrink_by_half_the_kerf_everywhere(pair):
    """Every vertex of a compensated cut ring is half a kerf inside the nominal removed region,
    and every point of the nominal edge is within half a kerf of the path (Hausdorff)."""
    comp, _ = pair
    kinds = {"pouch": "window", "adhesive": "adhesive", "rigid": "moat"}
    for layer in comp.layers:
        half = KERFS_MM[layer.material] / 2
        nominal = comp.removed[layer.name]
        cut = _cut_region(comp, layer.name, kinds[layer.role])
        assert cut.area < nominal.area
        assert nominal.covers(cut)
        # each edge of the path runs parallel to a nominal edge, half a kerf inside it
        assert shapely.distance(_edge_midpoints(cut), nominal.boundary) == pytest.approx(half, abs=TOL_MM), layer.name
        vertices = shapely.points(shapely.get_coordinates(shapely.get_rings(shapely.get_parts(cut))))
        assert shapely.distance(vertices, nominal.boundary).min() == pytest.approx(half, abs=TOL_MM), layer.name


def test_gaps_measured_across_are_narrower_by_the_kerf(pair):
    comp, _ = pair
    rigid = next(layer for layer in comp.layers if layer.role == "rigid")
    cut = _cut_region(comp, rigid.name, "moat")
    kerf = KERFS_MM[rigid.material]
    for joint in comp.linkage.joints:
        across = LineString([joint.to_plane(0.0, -5.0), joint.to_plane(0.0, 5.0)])
        assert across.intersection(cut).length == pytest.approx(joint.spec.gap_mm - kerf, abs=TOL_MM), joint.name
        # and the links either side are nominal plus half a kerf each: the part comes out nominal
        assert across.intersection(comp.removed[rigid.name]).length == pytest.approx(joint.spec.gap_mm, abs=TOL_MM)


def test_release_cuts_grow_the_outline_by_half_their_kerfs(pair):
    """The film cut by half the films' kerf, the bridge cuts by half the rigid layer's: each
    leaves its material at the nominal outline."""
    comp, _ = pair
    rigid = next(layer for layer in comp.layers if layer.role == "rigid")
    film_half = KERFS_MM["tpu"] / 2
    assert comp.kerf_mm[RELEASE_LAYER] == KERFS_MM["tpu"]
    release = closed_film_cut(p.shape for p in comp.paths_of(RELEASE_LAYER, "film_cut"))
    outline = comp.linkage.outline
    assert release.covers(outline)
    assert shapely.distance(_edge_midpoints(release), outline.exterior) == pytest.approx(film_half, abs=TOL_MM)
    assert release.area == pytest.approx(outline.buffer(film_half, join_style="mitre").area, rel=1e-9)
    rigid_half = KERFS_MM[rigid.material] / 2
    cuts = comp.paths_of(RELEASE_LAYER, "bridge_cut")
    assert cuts
    grown = outline.buffer(rigid_half, join_style="mitre").exterior
    for cut in cuts:
        points = shapely.points(shapely.get_coordinates(cut.shape))
        assert shapely.distance(points, grown).max() < TOL_MM  # every vertex on the grown outline
        assert shapely.distance(points, outline.exterior).min() == pytest.approx(rigid_half, abs=TOL_MM)


def test_the_settings_and_fabrication_sheets_state_the_kerf_used(pair):
    from export.fabrication import fabrication_text
    from export.settings import setting_rows

    comp, _ = pair
    rows = setting_rows(comp)
    rigid = next(layer for layer in comp.layers if layer.role == "rigid")
    joint = build_coupon(comp.design).test_joint
    for row in rows:
        if row.file == "coupon.dxf":
            # the coupon is drawn nominal, as it measures the kerf; its test joint is drawn as the part is
            own = row.layer.removeprefix(TEST_JOINT_PREFIX)
            if own != row.layer:
                assert row.kerf_mm == joint.kerf_mm[rigid.name if row.process == "bridge_cut" else own], row
            else:
                assert row.kerf_mm == 0.0, row
            continue
        # the bridge cut goes through the FR4 and is compensated like it
        layer = rigid.name if row.process == "bridge_cut" else row.layer
        assert row.kerf_mm == comp.kerf_mm[layer], row
    text = fabrication_text(comp)
    assert "Kerf compensation" in text
    assert f"| {comp.kerf_mm[RELEASE_LAYER]:g} |" in text


def test_kerf_functions_offset_a_square_exactly():
    square = shapely.box(0, 0, 10, 4)
    assert shrink_removed(square, 0.0) is square and grow_kept(square, 0.0) is square
    assert shrink_removed(square, 0.2).equals(shapely.box(0.1, 0.1, 9.9, 3.9))
    assert grow_kept(square, 0.2).equals(shapely.box(-0.1, -0.1, 10.1, 4.1))
    assert hole_radius(1.625, 0.12) == pytest.approx(1.565) and hole_radius(1.625, 0.0) == 1.625
    # a frame with a window: the window (a hole in the kept material) grows when the removed frame shrinks
    frame = shapely.box(0, 0, 10, 10).difference(shapely.box(3, 3, 7, 7))
    assert shrink_removed(frame, 0.2).equals(shapely.box(0.1, 0.1, 9.9, 9.9).difference(shapely.box(2.9, 2.9, 7.1, 7.1)))
