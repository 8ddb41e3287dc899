"""Geometry invariants every built laminate must satisfy, measured with shapely on the result.

Shared by the routing tests, the regression designs and the generated-design properties, so
every design is held to the same checks: the design rules pass; each pouch is enclosed by one
bond ring with its own channel and port and nothing else; open regions keep the design's bond
from each other and from the part's edge; every link is held to the frame by its bridges; no
piece of any layer is smaller than that layer's smallest feature, and none folds back on itself.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

from laminate.layout.base.joint_sizes import WINDOW_CLEARANCE_MM
from laminate.layout.base.port_sizes import FACES
from laminate.layout.base.shapes import polygons
from laminate.layout.layers.bridges import bridge_tabs
from laminate.layout.layers.paths import Laminate, Path, face_of_layer
from laminate.rules import narrowest_widths, run_rules

TOL_MM = 1e-6


def lines_of(paths: Iterable[Path]) -> list[LineString]:
    """The shapes of ``paths``, every one a ring or an open line (no circle)."""
    out = []
    for p in paths:
        assert isinstance(p.shape, LineString), p
        out.append(p.shape)
    return out


def closed_film_cut(lines: Iterable[LineString]) -> Polygon:
    """The outline the release film cut follows: its one ring, or its pieces joined, each end to
    the nearest start of another, by a straight chord across the gap it leaves at the edge mouths
    (they stand on one straight edge)."""
    pieces = list(lines)
    if len(pieces) == 1 and pieces[0].is_ring:
        return Polygon(pieces[0].coords)
    chain = [pieces.pop(0)]
    while pieces:
        end = Point(chain[-1].coords[-1])
        chain.append(pieces.pop(min(range(len(pieces)), key=lambda i: end.distance(Point(pieces[i].coords[0])))))
    return Polygon([c for line in chain for c in line.coords])


def systems(laminate: Laminate) -> dict[tuple[str, str], Polygon]:
    """(joint, face) -> the region its bond path encloses: the pouch inside its seal path united
    with its channel and port (mouth or pad)."""
    out: dict[tuple[str, str], Polygon] = {}
    for c in laminate.channels:
        system = shapely.union_all([laminate.layouts[c.joint].pouch_bonds[c.face], c.polygon, c.port])
        assert isinstance(system, Polygon), f"joint {c.joint!r}, {c.face} face: pouch, channel and port are not one region"
        out[(c.joint, c.face)] = system
    return out


def check_routing(laminate: Laminate) -> None:
    """Every pouch reaches its own port and nothing else on each face, with the design's bonds
    all round; a mouth crosses the part's edge and keeps the bond from the rest of it."""
    design = laminate.design
    linkage = laminate.linkage
    bond = design.channels.min_bond_mm
    width = design.channels.width_mm
    regions = systems(laminate)
    assert sorted(regions) == sorted((j.name, f) for j in linkage.joints for f in FACES), "one channel per pouch and face"
    port_link = linkage.link(design.port_link).polygon.buffer(TOL_MM)
    outline = linkage.outline
    edge = outline.exterior
    for face in FACES:
        mine = {c.joint: c for c in laminate.channels_on(face)}
        ports = {j: Point(c.port_centre) for j, c in mine.items()}
        for joint, c in mine.items():
            region = regions[(joint, face)]
            # the pouch interior united with its channel is one region that reaches its port ...
            assert isinstance(region, Polygon), (joint, face)
            assert region.buffer(TOL_MM).covers(ports[joint]), (joint, face)
            # ... and no other port of its face, and no other region of its face
            assert [j for j, p in ports.items() if region.buffer(TOL_MM).covers(p)] == [joint], (joint, face)
            # the port sits on the port link
            assert port_link.covers(c.port.intersection(outline)), (joint, face)
            # the channel is as wide as the design says, all along
            assert narrowest_widths([c.polygon], 4 * width)[0] == pytest.approx(width, abs=2e-3), (joint, face)
        same_face = [regions[(j, face)] for j in mine]
        tree = shapely.STRtree(same_face)
        for i, j in zip(*tree.query(same_face, predicate="dwithin", distance=bond), strict=True):
            if i < j:
                assert same_face[i].distance(same_face[j]) >= bond - TOL_MM, (face, i, j)
    windows = [pad.buffer(WINDOW_CLEARANCE_MM, join_style="mitre") for pad in laminate.sensor_pads.values()]
    # each pouch's seal path (the weld lies outside the interior; the faces' paths lie alike
    # within their welds' difference, the outer one measured)
    interiors = {name: shapely.union_all(list(layout.pouch_bonds.values())) for name, layout in laminate.layouts.items()}
    for c in laminate.channels:
        channel = shapely.union_all([c.polygon, c.port])
        if design.ports.style == "edge":
            # only the mouth leaves the outline, and the rest of the edge keeps its bond
            assert c.port.buffer(TOL_MM).covers(channel.difference(outline)), (c.joint, c.face, "outside")
            assert edge.difference(c.port.buffer(bond)).distance(channel) >= bond - TOL_MM, (c.joint, c.face, "edge")
        else:
            assert channel.distance(edge) >= bond - TOL_MM, (c.joint, c.face, "edge")
            assert outline.covers(channel), (c.joint, c.face)
        for window in windows:
            assert channel.distance(window) >= bond - TOL_MM, (c.joint, c.face, "window")
        for other, interior in interiors.items():
            if other != c.joint:
                assert channel.distance(interior) >= bond - TOL_MM, (c.joint, c.face, other)
    # the pouch itself keeps the films' clear land between its weld and a sensor window's (its
    # seal and the sensor spacing are the design's to choose), and the edge bond from the edge
    for layer in (s for s in laminate.layers if s.role == "pouch"):
        material = design.material_of(layer)
        welds = (material.weld_width_mm("bond") + material.weld_width_mm("cut_bond")) / 2.0
        for name, interior in interiors.items():
            for window in windows:
                assert interior.distance(window) - welds >= material.rules.min_bond_land_mm - TOL_MM, (layer.name, name)
    for name, interior in interiors.items():
        assert interior.distance(edge) >= bond - TOL_MM, name
    check_ports(laminate)


def check_ports(laminate: Laminate) -> None:
    """Edge style: each sealed region crosses the outline in one mouth whose open width (less
    one weld) takes the tube laid flat; the top and bottom mouths stand a tube and its
    clearance apart. Barb style: the hole lies inside its pad with the land, the two faces'
    barbs apart."""
    design = laminate.design
    ports = design.ports
    regions = systems(laminate)
    weld = max(design.material_of(layer).weld_width_mm("bond") for layer in laminate.layers if layer.role == "pouch")
    if ports.style == "edge":
        need = math.pi * ports.tube_od_mm / 2.0 + ports.mouth_margin_mm
        for (joint, face), region in regions.items():
            crossing = laminate.linkage.outline.exterior.intersection(region)
            pieces = [g for g in getattr(crossing, "geoms", [crossing]) if g.length > 0]
            assert len(pieces) == 1, (joint, face, "one mouth")
            assert pieces[0].length - weld >= need - 1e-6, (joint, face, pieces[0].length)
        apart = ports.tube_od_mm + ports.face_clearance_mm
        # no bridge where a tube goes in
        room = shapely.union_all([c.port for c in laminate.channels]).buffer(ports.tube_od_mm / 2.0 - 1e-6)
        assert not any(b.intersects(room) for b in laminate.bridges), "a bridge at a mouth"
    else:
        for c in laminate.channels:
            assert c.hole is not None and c.port.buffer(-(ports.barb_land_mm + weld / 2.0)).covers(c.hole), (c.joint, c.face)
        apart = ports.barb_flange_mm + ports.face_clearance_mm
    for top in laminate.channels_on("top"):
        for bottom in laminate.channels_on("bottom"):
            assert Point(top.port_centre).distance(Point(bottom.port_centre)) >= apart - 1e-6, (top.joint, bottom.joint)


def check_bond_rings(laminate: Laminate) -> None:
    """On every pouch layer each pouch interior lies in exactly one bond ring, which also holds
    its channel and port and no other pouch, and no two rings overlap."""
    for layer in (s for s in laminate.layers if s.role == "pouch"):
        rings = [Polygon(line) for line in lines_of(p for p in laminate.paths_of(layer.name, "bond") if p.kind == "pouch")]
        for a, b in itertools.combinations(rings, 2):
            assert a.intersection(b).area < 1e-6, layer.name
        for c in laminate.channels_on(face_of_layer(laminate.design, layer.name)):
            interior = laminate.layouts[c.joint].pouch_interior
            holders = [r for r in rings if r.buffer(TOL_MM).covers(interior)]
            assert len(holders) == 1, (layer.name, c.joint)
            assert holders[0].buffer(TOL_MM).covers(c.polygon) and holders[0].buffer(TOL_MM).covers(c.port), (layer.name, c.joint)
            others = [n for n, layout in laminate.layouts.items()
                      if n != c.joint and holders[0].intersects(layout.pouch_interior)]
            assert not others, (layer.name, c.joint, others)


def check_bridges(laminate: Laminate) -> None:
    """Each link has at least two bridges, each joining it to the frame with a web's width of
    rigid material across the moat."""
    design = laminate.design
    rigid = next(layer for layer in laminate.layers if layer.role == "rigid")
    web = design.material_of(rigid).rules.min_web_mm
    tabs = bridge_tabs(design, laminate.linkage, laminate.bridges, laminate.removed[rigid.name], laminate.sheet)
    for link in laminate.linkage.links:
        held = [tab for _, tab, _ in tabs[link.name] if tab is not None and narrowest_widths([tab], 10 * web)[0] >= web - 1e-3]
        assert len(held) >= max(2, design.fixtures.bridges_per_link), (link.name, [w for _, _, w in tabs[link.name]])


def check_no_small_pieces(laminate: Laminate) -> None:
    """No piece of material or of a cut-out in any layer smaller than that layer's smallest
    feature (a sliver or a tooth is what a badly merged outline leaves)."""
    for layer in laminate.layers:
        rules = laminate.design.material_of(layer).rules
        for what, geometry, least in (
            ("material", laminate.material[layer.name], rules.min_web_mm),
            ("cut-out", laminate.removed[layer.name], rules.min_cut_feature_mm),
        ):
            for piece in polygons(geometry):
                assert piece.area >= least * least, (layer.name, what, piece.area, piece.representative_point().wkt)


def folds(geometry) -> list[tuple[float, float]]:
    """The vertices at which a ring of ``geometry`` turns back on itself (within 0.08 deg): the
    ends of zero-width cracks and hairs, which no area or width measure reliably sees."""
    out = []
    for polygon in polygons(geometry):
        for ring in (polygon.exterior, *polygon.interiors):
            c = shapely.get_coordinates(ring)[:-1]
            a, b = c - np.roll(c, 1, axis=0), np.roll(c, -1, axis=0) - c
            norms = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
            cos = np.divide((a * b).sum(axis=1), norms, out=np.ones(len(c)), where=norms > 0)
            out += [(float(x), float(y)) for x, y in c[cos < -1.0 + 1e-6]]
    return out


def check_no_folds(laminate: Laminate) -> None:
    """No layer's material or cut-out has a ring that folds back on itself: a crack of material
    left across a cut (or a hair of cut into material) where two pieces failed to merge."""
    for layer in laminate.layers:
        for what, geometry in (("material", laminate.material[layer.name]), ("cut-out", laminate.removed[layer.name])):
            assert folds(geometry) == [], (layer.name, what, folds(geometry)[:3])


def check_laminate(laminate: Laminate) -> None:
    """Everything above, and no design rule fails."""
    failed = [(r.rule, r.value, r.limit, r.where) for r in run_rules(laminate) if r.status == "fail"]
    assert failed == []
    check_routing(laminate)
    check_bond_rings(laminate)
    check_bridges(laminate)
    check_no_small_pieces(laminate)
    check_no_folds(laminate)


def lane_crossings(laminate: Laminate, joint: str) -> tuple[float, ...]:
    """Routing ``s`` (from the joint's channel wall) where other pouches' channels cross the
    joint's axis, in order, mm."""
    layout = laminate.layouts[joint]
    chord = layout.joint.chord
    out = []
    for c in laminate.channels_on("top"):  # the bottom face's lanes lie under the top's
        if c.joint == joint:
            continue
        hit = c.centreline.intersection(chord)
        for point in getattr(hit, "geoms", [hit]):
            if point.geom_type == "Point":
                assert layout.frame is not None
                out.append(layout.frame.to_local((point.x, point.y))[0])
    return tuple(sorted(out))
