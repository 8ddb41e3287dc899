"""Geometry invariants of the layered laminate, on the shipped designs, generated chains and
outline-form designs: every expectation comes from the design's own values."""

from __future__ import annotations

import itertools
import math

import pytest
import shapely
from shapely.geometry import LinearRing, LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from conftest import (
    CHAIN_SIZES,
    GEOMETRY_KEYS,
    OBLIQUE_CHORD_MM,
    OBLIQUE_GAP_MM,
    OBLIQUE_RECT_MM,
    SHIPPED,
    THREE_AXES_X_MM,
    THREE_RECT_MM,
    design_for,
    laminate_for,
)
from invariants import closed_film_cut
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import RELEASE_LAYER, Circle, Laminate, face_of_layer
from laminate.layout.layers.registration import FIXTURE_LAYER

LENGTH_TOL_MM = 1e-6
AREA_TOL_MM2 = 1e-6


@pytest.fixture(params=GEOMETRY_KEYS)
def laminate(request) -> Laminate:
    """Each design the invariants are checked on (built once per session)."""
    return laminate_for(request.param)


def ring_polygon(path) -> Polygon:
    return Polygon(path.shape)


def layer_of_role(laminate: Laminate, role: str) -> list[str]:
    return [layer.name for layer in laminate.layers if layer.role == role]


def pouch_layer_of_face(laminate: Laminate, face: str) -> str:
    return next(name for name in layer_of_role(laminate, "pouch") if face_of_layer(laminate.design, name) == face)


def kerf_of(laminate: Laminate, layer: str) -> float:
    """The kerf a layer's cut paths are compensated for: its material's; the widest pouch film's
    for the release film cut through the bonded stack, the plate's for the fixture, mm."""
    design = laminate.design
    if layer == RELEASE_LAYER:
        return max(kerf_of(laminate, name) for name in layer_of_role(laminate, "pouch"))
    if layer == FIXTURE_LAYER:
        return design.material_library[design.fixtures.plate.material].kerf_mm
    return design.material_of(next(s for s in laminate.layers if s.name == layer)).kerf_mm


def max_half_kerf(laminate: Laminate) -> float:
    return max(kerf_of(laminate, layer.name) for layer in laminate.layers) / 2


def frame(laminate: Laminate) -> BaseGeometry:
    """The sheet border outside the moat: where the alignment holes belong."""
    moat_outer = laminate.linkage.outline.buffer(laminate.design.fixtures.moat_mm, join_style="mitre")
    return laminate.sheet.difference(moat_outer)


# --- joints and links -----------------------------------------------------------------------


def test_gap_equals_design_value_and_is_centred_on_the_axis(laminate):
    linkage = laminate.linkage
    assert linkage.joints, "every design here has joints"
    for joint in linkage.joints:
        gap = joint.spec.gap_mm
        parent, child = linkage.link(joint.parent).polygon, linkage.link(joint.child).polygon
        assert parent.distance(child) == pytest.approx(gap, abs=LENGTH_TOL_MM), joint.name
        # centred: each side of the gap is half the gap from the chord line
        assert parent.distance(joint.chord) == pytest.approx(gap / 2, abs=LENGTH_TOL_MM), joint.name
        assert child.distance(joint.chord) == pytest.approx(gap / 2, abs=LENGTH_TOL_MM), joint.name


def test_links_are_disjoint_and_with_the_gaps_make_up_the_outline(laminate):
    linkage = laminate.linkage
    assert sorted(link.name for link in linkage.links) == sorted(laminate.design.link_names)
    for link in linkage.links:
        assert isinstance(link.polygon, Polygon) and link.polygon.is_valid and link.polygon.area > 0, link.name
    for a, b in itertools.combinations(linkage.links, 2):
        assert not a.polygon.intersects(b.polygon), (a.name, b.name)
    pieces = shapely.union_all([link.polygon for link in linkage.links] + [joint.gap for joint in linkage.joints])
    assert linkage.outline.difference(pieces).area < AREA_TOL_MM2
    assert shapely.union_all([link.polygon for link in linkage.links]).within(linkage.outline.buffer(LENGTH_TOL_MM))


def test_joint_frames_follow_the_convention(laminate):
    """normal: unit, parent -> child across the gap; axis: normal turned clockwise; the chord
    runs along +axis between two points of the outline boundary."""
    linkage = laminate.linkage
    boundary = linkage.outline.exterior
    for joint in linkage.joints:
        nx, ny = joint.normal
        assert math.hypot(nx, ny) == pytest.approx(1.0)
        assert joint.axis == pytest.approx((ny, -nx))
        child = linkage.link(joint.child).polygon.centroid
        parent = linkage.link(joint.parent).polygon.centroid
        assert joint.to_local((child.x, child.y))[1] > 0, joint.name
        assert joint.to_local((parent.x, parent.y))[1] < 0, joint.name
        (x0, y0), (x1, y1) = joint.chord.coords[0], joint.chord.coords[-1]
        assert (x1 - x0) * joint.axis[0] + (y1 - y0) * joint.axis[1] > 0
        for end in (joint.chord.coords[0], joint.chord.coords[-1]):
            assert boundary.distance(Point(end)) < LENGTH_TOL_MM
        assert joint.origin == pytest.approx(((x0 + x1) / 2, (y0 + y1) / 2))
        assert joint.to_plane(*joint.to_local((3.0, -7.0))) == pytest.approx((3.0, -7.0))


def test_links_are_in_tree_order_from_the_base(laminate):
    linkage = laminate.linkage
    assert linkage.links[0].name == laminate.design.base_link
    assert linkage.links[0].parent_joint is None and linkage.links[0].depth == 0
    placed = {linkage.links[0].name}
    for link in linkage.links[1:]:
        joint = linkage.joint(link.parent_joint)
        assert joint.child == link.name and joint.parent in placed
        assert link.depth == linkage.link(joint.parent).depth + 1
        placed.add(link.name)
    assert sorted(j.name for j in linkage.joints) == sorted(j.name for j in laminate.design.joints)


# --- alignment holes ------------------------------------------------------------------------


def test_alignment_holes_are_identical_in_every_layer_and_sit_in_the_frame(laminate):
    """Same centres in every layer; each layer's circle is the nominal hole less half its kerf,
    so every layer's hole comes out at the nominal size."""
    design = laminate.design
    nominal = {(h.centre, h.radius_mm) for h in laminate.holes}
    assert len(nominal) == 4
    radius = design.fixtures.alignment_hole_diameter_mm / 2
    assert all(r == pytest.approx(radius) for _, r in nominal)
    for layer in laminate.layers:
        half_kerf = kerf_of(laminate, layer.name) / 2
        circles = [p.shape for p in laminate.paths_of(layer.name) if isinstance(p.shape, Circle)]
        assert sorted(c.centre for c in circles) == sorted(h.centre for h in laminate.holes), layer.name
        assert all(c.radius_mm + half_kerf == pytest.approx(radius) for c in circles), layer.name
    border = frame(laminate)
    for hole in laminate.holes:
        disk = Point(hole.centre).buffer(hole.radius_mm)
        assert disk.within(border), hole


def _sheet_symmetries(sheet: Polygon):
    """Every flip and turn of the sheet rectangle that maps it onto itself, but the identity."""
    minx, miny, maxx, maxy = sheet.bounds
    cx, cy = (minx + maxx) / 2, (miny + maxy) / 2
    maps = {
        "mirror left-right": lambda x, y: (2 * cx - x, y),
        "mirror top-bottom": lambda x, y: (x, 2 * cy - y),
        "turn 180": lambda x, y: (2 * cx - x, 2 * cy - y),
    }
    if math.isclose(maxx - minx, maxy - miny):
        maps.update({
            "turn 90": lambda x, y: (cx - (y - cy), cy + (x - cx)),
            "turn 270": lambda x, y: (cx + (y - cy), cy - (x - cx)),
            "mirror diagonal": lambda x, y: (cx + (y - cy), cy + (x - cx)),
            "mirror antidiagonal": lambda x, y: (cx - (y - cy), cy - (x - cx)),
        })
    return maps


def test_hole_pattern_has_no_symmetry(laminate):
    """A flipped or turned layer must not go on the pins: under every symmetry of the sheet some
    hole lands more than a hole diameter from every pin."""
    centres = [h.centre for h in laminate.holes]
    diameter = laminate.design.fixtures.alignment_hole_diameter_mm
    for name, move in _sheet_symmetries(laminate.sheet).items():
        moved = [move(*c) for c in centres]
        misses = [m for m in moved if min(math.dist(m, c) for c in centres) > diameter]
        assert misses, f"{name} maps the hole pattern onto itself"


def test_symmetry_check_catches_a_symmetric_pattern():
    """The check above is not vacuous: the four corners of the sheet are symmetric."""
    sheet = shapely.box(0, 0, 100, 60)
    corners = [(5, 5), (95, 5), (5, 55), (95, 55)]
    for move in _sheet_symmetries(sheet).values():
        moved = [move(*c) for c in corners]
        assert all(min(math.dist(m, c) for c in corners) < 1e-9 for m in moved)


# --- every path -----------------------------------------------------------------------------


# open paths: a second seal line round a pouch (none by default), a release cut across a bridge,
# the release film cut where it stops short of the edge mouths
OPEN_KINDS = {"seal", "bridge", "release_open"}


def test_every_path_is_closed_valid_and_on_the_sheet(laminate):
    sheet = laminate.sheet.buffer(max_half_kerf(laminate) + LENGTH_TOL_MM, join_style="mitre")
    known_layers = {layer.name for layer in laminate.layers} | {RELEASE_LAYER, FIXTURE_LAYER}
    assert laminate.paths
    for path in laminate.paths:
        assert path.layer in known_layers
        assert path.process in {"cut", "cut_bond", "bond", "mark", "film_cut", "bridge_cut"}
        shape = path.shape
        if isinstance(shape, Circle):
            assert shape.radius_mm > 0
            assert Point(shape.centre).buffer(shape.radius_mm).within(sheet), path
        elif path.kind in OPEN_KINDS:
            assert isinstance(shape, LineString) and not shape.is_ring and shape.length > 0, path
            assert shape.is_simple and shape.within(sheet), (path.layer, path.kind)
        else:
            assert isinstance(shape, LinearRing)
            coords = list(shape.coords)
            assert len(coords) >= 4 and coords[0] == coords[-1], path
            assert shape.is_valid and shape.is_simple, (path.layer, path.kind, shapely.is_valid_reason(shape))
            polygon = Polygon(shape)
            assert polygon.is_valid and polygon.area > AREA_TOL_MM2, (path.layer, path.kind)
            assert polygon.within(sheet), (path.layer, path.kind)


def test_no_path_is_drawn_twice_on_a_layer(laminate):
    seen = set()
    for path in laminate.paths:
        shape = path.shape
        key = ("circle", shape.centre, shape.radius_mm) if isinstance(shape, Circle) else shapely.normalize(shape).wkb
        assert (path.layer, key) not in seen, (path.layer, path.process, path.kind)
        seen.add((path.layer, key))


# --- pouches, adhesive and sensors ----------------------------------------------------------


def test_pouch_interior_is_length_by_width_and_spans_the_gap_evenly(laminate):
    linkage = laminate.linkage
    for joint in linkage.joints:
        pouch = joint.spec.pouch
        interior = laminate.layouts[joint.name].pouch_interior
        assert interior.area == pytest.approx(pouch.length_mm * pouch.width_mm, rel=1e-9), joint.name
        # half the interior less half the gap lies on each link: the pouch is bonded to both
        each_side = pouch.width_mm * (pouch.length_mm - joint.spec.gap_mm) / 2
        for link in (joint.parent, joint.child):
            on_link = interior.intersection(linkage.link(link).polygon).area
            assert on_link == pytest.approx(each_side, rel=1e-6), (joint.name, link)
        footprint = laminate.layouts[joint.name].pouch_footprint
        seal = pouch.seal_margin_mm
        assert footprint.area == pytest.approx((pouch.length_mm + 2 * seal) * (pouch.width_mm + 2 * seal), rel=1e-9)
        assert footprint.within(linkage.outline.buffer(LENGTH_TOL_MM)), joint.name


def test_each_pouch_is_sealed_by_its_own_bond_line_on_both_pouch_layers(laminate):
    outline = laminate.linkage.outline.buffer(LENGTH_TOL_MM)
    pouch_layers = layer_of_role(laminate, "pouch")
    assert len(pouch_layers) == 2
    held = []
    for name in pouch_layers:
        face = face_of_layer(laminate.design, name)
        bonds = [ring_polygon(p) for p in laminate.paths_of(name, "bond") if p.kind == "pouch"]
        holders = {}
        for joint, layout in laminate.layouts.items():
            mine = [b for b in bonds if b.buffer(LENGTH_TOL_MM).covers(layout.pouch_interior)]
            assert len(mine) == 1, (name, joint)
            holders[joint] = mine[0]
        for a, b in itertools.combinations(bonds, 2):
            assert a.intersection(b).area < AREA_TOL_MM2, name  # pouches do not share gas
        mouths = shapely.union_all([c.port for c in laminate.channels_on(face)]).buffer(LENGTH_TOL_MM)
        for bond in bonds:
            # the release cut opens a pouch's system only at its own mouth (never for barb pads)
            assert mouths.covers(bond.difference(outline)), name
        held.append(holders)
    # the antagonistic pouches and their channels lie exactly over each other, off the port link
    port_link = laminate.linkage.link(laminate.design.port_link).polygon.buffer(LENGTH_TOL_MM)
    for joint in laminate.layouts:
        apart = held[0][joint].symmetric_difference(held[1][joint])
        assert port_link.buffer(laminate.design.ports.mouth_past_mm + 1.0).covers(apart), joint


def test_no_adhesive_inside_any_inflating_region(laminate):
    adhesive_layers = layer_of_role(laminate, "adhesive")
    assert adhesive_layers
    for name in adhesive_layers:
        material = laminate.material[name]
        for joint, layout in laminate.layouts.items():
            interior = layout.pouch_interior
            assert material.intersection(interior).area < AREA_TOL_MM2, (name, joint)
            assert interior.difference(laminate.removed[name]).area < AREA_TOL_MM2, (name, joint)
            # the seal band is still glued to both links, or the pouch would not pull them
            band = layout.pouch_footprint.difference(interior)
            for link in (layout.joint.parent, layout.joint.child):
                glued = material.intersection(band).intersection(laminate.linkage.link(link).polygon).area
                assert glued > AREA_TOL_MM2, (name, joint, link)


def test_sensor_pads_sit_in_their_joint_region_and_in_a_pouch_layer_window(laminate):
    linkage = laminate.linkage
    design = laminate.design
    pads = laminate.sensor_pads
    for joint in linkage.joints:
        sensor = design.sensor_of(joint.spec)
        assert {face for (name, face) in pads if name == joint.name} == set(sensor.faces)
    for (joint_name, face), pad in pads.items():
        joint = linkage.joint(joint_name)
        layout = laminate.layouts[joint_name]
        sensor = design.sensor_of(joint.spec)
        assert pad.area == pytest.approx(sensor.length_mm * sensor.width_mm, rel=1e-9)
        assert layout.region.buffer(LENGTH_TOL_MM).covers(pad), (joint_name, face)
        for link in (joint.parent, joint.child):  # the package spans the gap
            assert pad.intersection(linkage.link(link).polygon).area > AREA_TOL_MM2, (joint_name, link)
        assert pad.distance(layout.pouch_footprint) >= sensor.spacing_mm - LENGTH_TOL_MM
        layer = pouch_layer_of_face(laminate, face)
        # the cut-and-bond rings inside the part: the sheet outline and the holes are outside it
        windows = [
            ring_polygon(p) for p in laminate.paths_of(layer, "cut_bond")
            if isinstance(p.shape, LinearRing) and ring_polygon(p).within(linkage.outline.buffer(LENGTH_TOL_MM))
        ]
        assert len(windows) == sum(1 for (_, f) in pads if f == face), (layer, "one window per pad")
        holding = [w for w in windows if w.buffer(LENGTH_TOL_MM).covers(pad)]
        assert len(holding) == 1, (joint_name, face, layer)
        window = holding[0]
        for bond in laminate.paths_of(layer, "bond"):
            assert window.intersection(ring_polygon(bond)).area < AREA_TOL_MM2, (joint_name, face)
        rigid = layer_of_role(laminate, "rigid")[0]
        marks = [ring_polygon(p) for p in laminate.paths_of(rigid, "mark")]
        assert any(m.symmetric_difference(pad).area < AREA_TOL_MM2 for m in marks), \
            (joint_name, "placement mark on the rigid layer")


# --- rigid layer, bridges and release -------------------------------------------------------


def test_rigid_links_are_held_to_the_frame_by_bridges(laminate):
    linkage = laminate.linkage
    border = frame(laminate)
    assert laminate.bridges
    for link in linkage.links:
        held = [b for b in laminate.bridges if b.intersection(link.polygon).area > AREA_TOL_MM2]
        assert held, f"link {link.name!r} touches no bridge"
        # every link here has at least two long edges on the outline, so it gets them all
        assert len(held) == laminate.design.fixtures.bridges_per_link, link.name
    for bridge in laminate.bridges:
        assert bridge.intersection(border).area > AREA_TOL_MM2
        assert bridge.intersects(linkage.outline.exterior)  # the release cut severs it
    rigid = layer_of_role(laminate, "rigid")[0]
    before_release = laminate.sheet.difference(laminate.removed[rigid])
    assert isinstance(before_release, Polygon), "the cut rigid sheet must hang together in one piece"
    released = laminate.material[rigid]
    assert released.equals(shapely.union_all([link.polygon for link in linkage.links]))
    assert len(getattr(released, "geoms", [released])) == len(linkage.links)


def test_release_film_cut_is_the_outline_and_the_fr4_cut_only_crosses_bridges(laminate):
    release = laminate.paths_of(RELEASE_LAYER)
    films = [p for p in release if p.process == "film_cut"]
    bridges = [p for p in release if p.process == "bridge_cut"]
    assert films and len(films) + len(bridges) == len(release)
    # the film cut runs half the films' kerf outside the outline, so the films come out nominal
    half_kerf = kerf_of(laminate, RELEASE_LAYER) / 2
    path = closed_film_cut(f.shape for f in films)
    outline = laminate.linkage.outline
    nominal = path.buffer(-half_kerf, join_style="mitre") if half_kerf else path
    assert nominal.symmetric_difference(outline).area < 1e-4
    assert path.exterior.distance(outline.exterior) == pytest.approx(half_kerf, abs=LENGTH_TOL_MM)
    # one piece, a ring unless edge mouths break it: it stops short of every mouth (no sealing
    # cut runs across one), and nowhere else
    mouths = [c.port for c in laminate.channels if not outline.covers(c.port)]
    assert all(f.shape.is_ring for f in films) == (not mouths)
    cut = shapely.union_all([f.shape for f in films])
    for mouth in mouths:
        assert cut.distance(mouth) > 0.0
    gaps = path.exterior.difference(cut.buffer(LENGTH_TOL_MM))
    assert all(shapely.union_all(mouths).buffer(2.0).covers(g) for g in shapely.get_parts(gaps))
    # the FR4 cut: on the outline grown by half the rigid kerf, across every bridge and nowhere else
    rigid_half = kerf_of(laminate, layer_of_role(laminate, "rigid")[0]) / 2
    overlap = laminate.design.fixtures.release.bridge_overlap_mm
    zones = shapely.union_all([b.buffer(overlap + LENGTH_TOL_MM, join_style="mitre") for b in laminate.bridges])
    line = outline.buffer(rigid_half, join_style="mitre").exterior
    for cut in bridges:
        assert cut.shape.within(zones) and cut.shape.distance(line) < LENGTH_TOL_MM
        assert cut.shape.hausdorff_distance(cut.shape.intersection(line.buffer(LENGTH_TOL_MM))) < 1e-4
    cut_lines = shapely.union_all([p.shape for p in bridges])
    for bridge in laminate.bridges:
        # severed: the cut splits the bridge in two
        assert len(shapely.get_parts(bridge.difference(cut_lines.buffer(1e-4)))) == 2
        assert bridge.buffer(overlap - 1e-3, join_style="mitre").exterior.intersects(cut_lines)


# --- the chain form -------------------------------------------------------------------------


@pytest.mark.parametrize("key", [*SHIPPED, *(f"chain_{n}" for n in CHAIN_SIZES)])
def test_chain_joints_sit_where_the_chain_puts_them(key):
    """Joint i sits at the end of the centre line of the links before it, its axis at axis_deg
    (default 90 + heading/2) from the incoming link, and its chord crosses the link width."""
    design = design_for(key)
    linkage = laminate_for(key).linkage
    chain = design.linkage.chain
    assert chain is not None
    heading = 0.0
    point = (chain.base.length_mm, 0.0)
    width = chain.base.width_mm
    previous = chain.base.name
    for link in chain.links:
        spec = link.joint
        joint = linkage.joint(spec.name)
        link_width = link.width_mm or width
        assert (joint.parent, joint.child) == (previous, link.name)
        axis_deg = spec.axis_deg if spec.axis_deg is not None else 90.0 + link.heading_deg / 2
        chord_deg = math.degrees(math.atan2(joint.axis[1], joint.axis[0]))
        off = (chord_deg - math.degrees(heading) - axis_deg) % 180.0  # a line: direction mod 180
        assert min(off, 180.0 - off) == pytest.approx(0.0, abs=1e-6), spec.name
        if link.heading_deg == 0 and link_width == width:
            assert joint.chord_length_mm == pytest.approx(width / math.sin(math.radians(axis_deg)), rel=1e-9)
            assert joint.origin == pytest.approx(point, abs=1e-6)
        elif spec.axis_deg is None and link_width == width:
            assert joint.chord_length_mm == pytest.approx(width / math.cos(math.radians(link.heading_deg / 2)), rel=1e-9)
            assert joint.origin == pytest.approx(point, abs=1e-6)
        heading += math.radians(link.heading_deg)
        point = (point[0] + link.length_mm * math.cos(heading), point[1] + link.length_mm * math.sin(heading))
        width = link_width
        previous = link.name
    assert linkage.end_effector == pytest.approx(point, abs=1e-6)
    assert linkage.end_effector_link == chain.links[-1].name


# --- the outline form -----------------------------------------------------------------------


def test_oblique_axis_line_is_extended_to_the_outline():
    linkage = laminate_for("outline_oblique").linkage
    (joint,) = linkage.joints
    assert (joint.parent, joint.child) == ("base", "arm")
    ends = sorted([tuple(joint.chord.coords[0]), tuple(joint.chord.coords[-1])])
    assert ends[0] == pytest.approx(OBLIQUE_CHORD_MM[0]) and ends[1] == pytest.approx(OBLIQUE_CHORD_MM[1])
    (x0, y0), (x1, y1) = OBLIQUE_CHORD_MM
    assert joint.chord_length_mm == pytest.approx(math.hypot(x1 - x0, y1 - y0))
    assert joint.normal[0] > 0, "the normal points from base (left) to arm (right)"
    # each link: its trapezoid of the rectangle less half the gap strip along the chord
    width, height = OBLIQUE_RECT_MM
    left = height * (x0 + x1) / 2
    half_gap = joint.chord_length_mm * OBLIQUE_GAP_MM / 2
    assert linkage.link("base").polygon.area == pytest.approx(left - half_gap, rel=1e-9)
    assert linkage.link("arm").polygon.area == pytest.approx(width * height - left - half_gap, rel=1e-9)
    outline = design_for("outline_oblique").linkage.outline
    assert outline is not None
    for named in outline.links:
        assert linkage.link(named.name).polygon.contains(Point(named.at_mm))


def test_three_link_outline_tree_comes_from_adjacency_and_the_named_base(outline_data):
    linkage = laminate_for("outline_three").linkage
    width, height = THREE_RECT_MM
    assert linkage.base == "mid"
    assert {j.name: (j.parent, j.child) for j in linkage.joints} == {"jl": ("mid", "left"), "jr": ("mid", "right")}
    assert {link.name: link.depth for link in linkage.links} == {"mid": 0, "left": 1, "right": 1}
    for name, x in THREE_AXES_X_MM.items():
        assert linkage.joint(name).origin == pytest.approx((x, height / 2))
        assert linkage.joint(name).chord_length_mm == pytest.approx(height)
    # the default tool point: middle of the far edge of the last link in tree order
    tip = linkage.links[-1].name
    far_x = 0.0 if tip == "left" else width
    assert linkage.end_effector == pytest.approx((far_x, height / 2))

    # the same outline with the base at one end is a serial chain left -> mid -> right
    data = outline_data("three")
    data["linkage"]["outline"]["base"] = "left"
    chain = build_laminate(design_from_data(data)).linkage
    assert [link.name for link in chain.links] == ["left", "mid", "right"]
    assert [link.depth for link in chain.links] == [0, 1, 2]
    assert [(j.name, j.parent, j.child) for j in chain.joints] == [("jl", "left", "mid"), ("jr", "mid", "right")]
    assert chain.path_to_base("right") == (chain.joint("jr"), chain.joint("jl"))
    assert chain.end_effector == pytest.approx((width, height / 2))
    assert chain.joint("jr").normal == pytest.approx((1.0, 0.0))
