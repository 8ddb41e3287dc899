"""Geometry invariants every built laminate must satisfy, measured with shapely on the result.

Shared by the routing tests, the regression designs and the generated-design properties, so
every design is held to the same checks: the design rules pass; each pouch is enclosed by one
bond ring with its own channel and port and nothing else; open regions keep the design's bond
from each other and from the part's edge; every link is held to the frame by its bridges; no
piece of any layer is smaller than that layer's smallest feature.
"""

from __future__ import annotations

import itertools

import pytest
import shapely
from shapely.geometry import Point, Polygon

from laminate.bridges import bridge_tabs
from laminate.geometry import Laminate, polygons
from laminate.joint_regions import WINDOW_CLEARANCE_MM
from laminate.rules import narrowest_widths, run_rules

TOL_MM = 1e-6


def systems(laminate: Laminate) -> dict[str, Polygon]:
    """joint -> its pouch interior united with its channel and port pad."""
    return {
        c.joint: shapely.union_all([laminate.layouts[c.joint].pouch_interior, c.polygon, c.port])
        for c in laminate.channels
    }


def check_routing(laminate: Laminate) -> None:
    """Every pouch reaches its own port and nothing else, with the design's bonds all round."""
    design = laminate.design
    linkage = laminate.linkage
    bond = design.channels.min_bond_mm
    width = design.channels.width_mm
    regions = systems(laminate)
    assert sorted(regions) == sorted(j.name for j in linkage.joints), "one channel per pouch"
    ports = {c.joint: Point(c.port_centre) for c in laminate.channels}
    base = linkage.link(linkage.base).polygon
    for c in laminate.channels:
        region = regions[c.joint]
        # the pouch interior united with its channel is one region that reaches its port ...
        assert isinstance(region, Polygon), c.joint
        assert region.covers(ports[c.joint]), c.joint
        # ... and no other port, and no other pouch's region
        assert [j for j, p in ports.items() if region.covers(p)] == [c.joint]
        # the port pad sits on the base link, an edge bond inside the outline
        assert base.buffer(TOL_MM).covers(c.port), c.joint
        # the channel is as wide as the design says, all along
        assert narrowest_widths([c.polygon], 4 * width)[0] == pytest.approx(width, abs=2e-3), c.joint
    # no two channels meet, and every bond between two open regions is at least the design's
    tree = shapely.STRtree(list(regions.values()))
    names = list(regions)
    for i, j in zip(*tree.query(list(regions.values()), predicate="dwithin", distance=bond)):
        if i < j:
            assert regions[names[i]].distance(regions[names[j]]) >= bond - TOL_MM, (names[i], names[j])
    edge = linkage.outline.exterior
    windows = [pad.buffer(WINDOW_CLEARANCE_MM, join_style="mitre") for pad in laminate.sensor_pads.values()]
    interiors = {name: layout.pouch_interior for name, layout in laminate.layouts.items()}
    for c in laminate.channels:
        channel = shapely.union_all([c.polygon, c.port])
        assert channel.distance(edge) >= bond - TOL_MM, (c.joint, "edge")
        assert linkage.outline.covers(channel), c.joint
        for window in windows:
            assert channel.distance(window) >= bond - TOL_MM, (c.joint, "window")
        for other, interior in interiors.items():
            if other != c.joint:
                assert channel.distance(interior) >= bond - TOL_MM, (c.joint, other)
    # the pouch itself keeps the films' clear land between its weld and a sensor window's (its
    # seal and the sensor spacing are the design's to choose), and the edge bond from the edge
    for layer in (l for l in laminate.layers if l.role == "pouch"):
        material = design.material_of(layer)
        welds = (material.weld_width_mm("bond") + material.weld_width_mm("cut_bond")) / 2.0
        for name, interior in interiors.items():
            for window in windows:
                assert interior.distance(window) - welds >= material.rules.min_bond_land_mm - TOL_MM, (layer.name, name)
    for name, interior in interiors.items():
        assert interior.distance(edge) >= bond - TOL_MM, name


def check_bond_rings(laminate: Laminate) -> None:
    """On every pouch layer each pouch interior lies in exactly one bond ring, which also holds
    its channel and port and no other pouch, and no two rings overlap."""
    for layer in (l.name for l in laminate.layers if l.role == "pouch"):
        rings = [Polygon(p.shape) for p in laminate.paths_of(layer, "bond")]
        for a, b in itertools.combinations(rings, 2):
            assert a.intersection(b).area < 1e-6, layer
        for c in laminate.channels:
            interior = laminate.layouts[c.joint].pouch_interior
            holders = [r for r in rings if r.buffer(TOL_MM).covers(interior)]
            assert len(holders) == 1, (layer, c.joint)
            assert holders[0].buffer(TOL_MM).covers(c.polygon) and holders[0].buffer(TOL_MM).covers(c.port), (layer, c.joint)
            others = [n for n, l in laminate.layouts.items() if n != c.joint and holders[0].intersects(l.pouch_interior)]
            assert not others, (layer, c.joint, others)


def check_bridges(laminate: Laminate) -> None:
    """Each link has at least two bridges, each joining it to the frame with a web's width of
    rigid material across the moat."""
    design = laminate.design
    rigid = next(l for l in laminate.layers if l.role == "rigid")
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


def check_laminate(laminate: Laminate) -> None:
    """Everything above, and no design rule fails."""
    failed = [(r.rule, r.value, r.limit, r.where) for r in run_rules(laminate) if r.status == "fail"]
    assert failed == []
    check_routing(laminate)
    check_bond_rings(laminate)
    check_bridges(laminate)
    check_no_small_pieces(laminate)


def lane_crossings(laminate: Laminate, joint: str) -> tuple[float, ...]:
    """Routing ``s`` (from the joint's channel wall) where other pouches' channels cross the
    joint's axis, in order, mm."""
    layout = laminate.layouts[joint]
    chord = layout.joint.chord
    out = []
    for c in laminate.channels:
        if c.joint == joint:
            continue
        hit = c.centreline.intersection(chord)
        for point in getattr(hit, "geoms", [hit]):
            if point.geom_type == "Point":
                out.append(layout.frame.to_local((point.x, point.y))[0])
    return tuple(sorted(out))
