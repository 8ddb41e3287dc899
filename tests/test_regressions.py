"""One small design for each mechanism issue 10 found refusing buildable designs (or building
broken ones); each now builds and keeps every geometry invariant. The comment on each says what
the old code did with it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from design_examples import chain_data
from invariants import check_laminate, folds, lane_crossings
from laminate.design.spec import design_from_data
from laminate.layout.base.shapes import polygons
from laminate.layout.build import build_laminate
from laminate.layout.layers.assemble import ZONE_MERGE_WEBS, bottom_windows
from laminate.layout.layers.bridges import bridge_tabs, moat_outer
from laminate.rules import run_rules


def _joint(name: str, **extra: Any) -> dict[str, Any]:
    return {"name": name, "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 9}, **extra}


def _chain(base: dict[str, Any], *links: dict[str, Any]) -> dict[str, Any]:
    return {"name": "regression", "linkage": {"chain": {"base": {"name": "base", **base}, "links": list(links)}}}


def _link(name: str, length: float, joint: dict[str, Any], **extra: Any) -> dict[str, Any]:
    return {"name": name, "length_mm": length, "joint": joint, **extra}


Arm = tuple[int, float, list[float], float, str]
"""(hub side 0 +x / 1 +y / 2 -x / 3 -y, width, joint distances from the hub side, length, name)"""


def _tree(hub: tuple[float, float], arms: list[Arm], base: str = "hub") -> dict[str, Any]:
    """A rectangular hub with straight arms, each split by square axes at the given distances."""
    hx, hy = hub[0] / 2, hub[1] / 2
    pieces = [shapely.box(-hx, -hy, hx, hy)]
    links: list[dict[str, Any]] = [{"name": "hub", "at_mm": [0.0, 0.0]}]
    joints = []
    for side, width, distances, length, name in arms:
        out = [(1, 0), (0, 1), (-1, 0), (0, -1)][side]
        along = (-out[1], out[0])
        half = hx if side % 2 == 0 else hy

        def at(u: float, v: float, out=out, along=along, half=half) -> list[float]:
            return [out[0] * (half + u) + along[0] * v, out[1] * (half + u) + along[1] * v]

        w = width / 2
        pieces.append(Polygon([at(0, -w), at(length, -w), at(length, w), at(0, w)]))
        marks = distances + [length]
        for i, d in enumerate(distances):
            joints.append(_joint(f"{name}_j{i + 1}", axis={"from_mm": at(d, -w), "to_mm": at(d, w)}))
            links.append({"name": f"{name}{i + 1}", "at_mm": at((d + marks[i + 1]) / 2, 0)})
    outline = shapely.union_all(pieces, grid_size=1e-6)
    assert isinstance(outline, shapely.Polygon)
    points = [[round(x, 4), round(y, 4)] for x, y in list(outline.exterior.coords)[:-1]]
    return {"name": "regression", "linkage": {"outline": {"points_mm": points, "links": links, "base": base, "joints": joints}}}


def _build(data: dict[str, Any]):
    laminate = build_laminate(design_from_data(data, "<regression>"))
    check_laminate(laminate)
    return laminate


def _gap_side_is_one_edge(laminate, link: str, joint: str) -> None:
    """The link ends at the joint's cut: no tooth of it is left beyond the cut line (past a
    step, where a gap that stopped short of the outline left one)."""
    j = laminate.linkage.joint(joint)
    polygon = laminate.linkage.link(link).polygon
    side = -1.0 if link == j.parent else 1.0
    t = [side * j.to_local(c)[1] for c in shapely.get_coordinates(polygon)]
    assert min(t) == pytest.approx(j.spec.gap_mm / 2, abs=1e-6), f"{link!r} reaches past its cut along {joint!r}"


# --- 1. a step in the outline at a joint -------------------------------------------------------


def test_base_a_fraction_wider_than_link_1():
    """40.2 mm against 40.0: the old code laid the ports along the 0.1 mm step and refused the
    design for want of base room. The step is smaller than a web, so the corners merge."""
    lam = _build(_chain({"length_mm": 50, "width_mm": 40.2},
                        _link("link1", 40, _joint("j1"), width_mm=40.0), _link("link2", 35, _joint("j2"))))
    _gap_side_is_one_edge(lam, "base", "j1")


def test_base_much_wider_than_link_1_is_cut_cleanly():
    """A 5 mm step each side: the old code left a tooth on the base beyond the chord (or refused
    the ports); the gap now runs along the whole width of the wider link."""
    lam = _build(_chain({"length_mm": 50, "width_mm": 50},
                        _link("link1", 40, _joint("j1"), width_mm=40.0), _link("link2", 35, _joint("j2"))))
    _gap_side_is_one_edge(lam, "base", "j1")
    _gap_side_is_one_edge(lam, "link1", "j1")


def test_base_narrower_than_link_1_behind_an_oblique_axis():
    """The old code built it with a 0.37 mm tooth of the wider link failing min_web."""
    lam = _build(_chain({"length_mm": 55, "width_mm": 36},
                        _link("link1", 45, _joint("j1", axis_deg=70), width_mm=40.0), _link("link2", 35, _joint("j2"))))
    _gap_side_is_one_edge(lam, "link1", "j1")


def test_oblique_first_axis_with_a_step():
    """The old code refused it: "12.08 mm of length and 9.20 mm of width missing", neither true."""
    _build(_chain({"length_mm": 55, "width_mm": 40.5},
                  _link("link1", 45, _joint("j1", axis_deg=60), width_mm=40.0), _link("link2", 35, _joint("j2"))))


@pytest.mark.parametrize("axis_deg", [None, 90.0])
def test_turn_at_the_first_joint(axis_deg):
    joint = _joint("j1") if axis_deg is None else _joint("j1", axis_deg=axis_deg)
    _build(_chain({"length_mm": 50, "width_mm": 40},
                  _link("link1", 40, joint, heading_deg=30), _link("link2", 35, _joint("j2"))))


def test_turns_and_steps_at_every_joint():
    """Headings, oblique axes and widths changing at every joint; the old code refused it."""
    _build(_chain(
        {"length_mm": 55, "width_mm": 41.3},
        _link("link1", 45, _joint("j1", axis_deg=95), width_mm=40.1, heading_deg=20),
        _link("link2", 45, _joint("j2", axis_deg=80), width_mm=38.7, heading_deg=-25),
        _link("link3", 35, _joint("j3"), width_mm=38.9, heading_deg=15),
    ))


def test_links_meeting_at_oblique_axes_make_one_outline():
    """United from clipped rectangles, these links were 1e-14 mm apart and the old code said
    "the chain's links do not join into one outline". Built exactly, they are one polygon."""
    pouch = lambda length, w, s: {"length_mm": length, "width_mm": w, "seal_margin_mm": s}  # noqa: E731
    data = _chain(
        {"length_mm": 68.37, "width_mm": 40.89},
        _link("link1", 52.46, {"name": "j1", "gap_mm": 1.26, "pouch": pouch(7.56, 7.41, 2.0), "axis_deg": 68.99},
              width_mm=42.77, heading_deg=-37.52),
        _link("link2", 62.36, {"name": "j2", "gap_mm": 0.81, "pouch": pouch(11.02, 8.86, 1.64), "axis_deg": 115.7},
              width_mm=48.56),
        _link("link3", 53.38, {"name": "j3", "gap_mm": 1.64, "pouch": pouch(9.81, 11.21, 1.52), "axis_deg": 126.11},
              width_mm=51.11),
        _link("link4", 50.36, {"name": "j4", "gap_mm": 1.43, "pouch": pouch(10.03, 6.38, 1.76), "axis_deg": 73.15},
              width_mm=41.25, heading_deg=34.85),
    )
    lam = _build(data)
    assert isinstance(lam.linkage.outline, Polygon) and not lam.linkage.outline.interiors


def test_links_a_hair_apart_in_width_leave_no_crack():
    """Widths differing by round-off: no zero-width crack into the outline along the axis, so
    each joint region spans the links' full width."""
    lam = _build(_chain({"length_mm": 50, "width_mm": 47.0},
                        _link("link1", 40, _joint("j1"), width_mm=47.0 + 1e-12), _link("link2", 40, _joint("j2"), width_mm=47.0)))
    for name, layout in lam.layouts.items():
        lo, hi = layout.s_range
        assert hi - lo == pytest.approx(47.0, abs=1e-6), name


# --- 2. an arm narrower than the hub it leaves -----------------------------------------------


def test_arm_narrower_than_the_hub_with_its_first_joint_close_to_the_hub():
    """First joint 10 mm from the hub side: the old code's channel started its wall walk at the
    concave corner behind the ports and "turns back on itself"."""
    _build(_tree((90, 90), [(0, 36, [10, 40], 60, "arm")]))


# --- 3. a stem as the base --------------------------------------------------------------------


def test_stem_as_base_with_a_hub_of_three_arms():
    """Arms 30 mm wide beyond a hub on a stem: the old code kept every channel's offset from the
    stem all the way out and refused the arms ("1.80 mm missing"); lanes now start again from
    the wall in each arm. (The stem is 48 mm wide for its 7 ports per face at the default
    pitch, which stands top and bottom mouths 15 % beyond port_separation's limit.)"""
    lam = _build(_tree((110, 110), [(2, 48, [18], 70, "stem"), (0, 30, [13, 42], 65, "r"),
                                    (1, 30, [13, 42], 65, "u"), (3, 30, [13, 42], 65, "d")], base="stem1"))
    # the channel passing each arm's first joint runs in the arm's first lane from its wall
    w, b = lam.design.channels.width_mm, lam.design.channels.min_bond_mm
    for arm in ("r", "u", "d"):
        layout = lam.layouts[f"{arm}_j1"]
        wall = layout.frame.chord_s[0]
        assert [s - wall for s in lane_crossings(lam, f"{arm}_j1")] == pytest.approx([b + w / 2], abs=1e-6), arm


# --- 4. bridges at inside corners -------------------------------------------------------------


def test_every_link_of_a_six_joint_tree_hangs_on_two_real_bridges():
    """The old code put one of the hub's two bridges at an inside corner, where the moat cut it
    free: the hub hung on one bridge and the rule, counting bridges, passed."""
    lam = _build(_tree((110, 110), [(0, 34, [14, 44], 70, "r"), (1, 34, [14, 44], 70, "u"), (3, 34, [14, 44], 70, "d")]))
    tabs = bridge_tabs(lam.design, lam.linkage, lam.bridges, lam.removed["fr4"], lam.sheet)
    assert all(tab is not None for _, tab, _ in tabs["hub"])


def test_the_bridges_rule_fails_a_link_held_by_a_bridge_the_moat_cuts_free():
    """Move one of the hub's bridges into an inside corner: the rule counts what really holds
    the hub, fails, and names it."""
    lam = build_laminate(design_from_data(_tree((110, 110), [(0, 34, [14], 40, "r"), (1, 34, [14], 40, "u")])))
    hub = lam.linkage.link("hub").polygon
    corner = (55.0, 17.0)  # where the right arm leaves the hub's right side
    moved = shapely.box(corner[0] - 0.5 - 0.05, corner[1], corner[0] - 0.5 + 1.0, corner[1] + 2.05)
    hub_bridges = [b for b in lam.bridges if b.intersection(hub).area > 1e-9]
    bridges = tuple(moved if b is hub_bridges[0] else b for b in lam.bridges)
    rigid_removed = lam.removed["fr4"].union(hub_bridges[0]).difference(moved)
    broken = dataclasses.replace(lam, bridges=bridges, removed={**lam.removed, "fr4": rigid_removed})
    result = {r.rule: r for r in run_rules(broken)}["bridges"]
    assert result.status == "fail" and result.value == 1 and "link 'hub'" in result.where, result


# --- 5. steps under a web at shallow turns: the moat's hairline ---------------------------------


def test_merged_steps_at_shallow_turns_leave_no_crack_across_a_gap():
    """Steps under a web (merged into corners) at turns of 0.15 and 3 deg. The old code took
    the moat's spikes off by uniting the part with the moat's opening, whose rebuilt edge came
    back a hair off link1's side; the hairline of uncut FR4 between them crossed j2's gap, the
    cut region folded back along it (a tooth across the gap in the kerf-compensated path) and
    min_cut_feature refused the design: "0.136 mm where at least 0.3 mm is needed"."""
    lam = _build(_chain({"length_mm": 50, "width_mm": 43.1},
                        _link("link1", 32, _joint("j1"), width_mm=42.53, heading_deg=0.15),
                        _link("link2", 40, _joint("j2"), width_mm=43.2, heading_deg=3.0)))
    narrowest = {r.rule: r for r in run_rules(lam)}["min_cut_feature"]
    assert narrowest.value == pytest.approx(1.0, abs=1e-3)  # the gaps, as designed
    assert folds(lam.removed["fr4"]) == []  # the crack's end, where the old cut region folded back


# --- 6. a gap's side a hair from an outline vertex, and from a slanted edge ----------------------


def _one_joint_outline(points: list[list[float]], axis: tuple[list[float], list[float]], link1_at: float) -> dict[str, Any]:
    links = [{"name": "base", "at_mm": [20.0, 0.0]}, {"name": "link1", "at_mm": [link1_at, 0.0]}]
    joint = _joint("j1", axis={"from_mm": axis[0], "to_mm": axis[1]})
    return {"name": "regression", "linkage": {"outline": {"points_mm": points, "links": links, "base": "base",
                                                          "joints": [joint]}}}


def test_an_outline_vertex_a_micron_beyond_a_gap_leaves_no_tooth():
    """The outline's widest vertices 1 um beyond j1's gap. The old gap stopped at its side line,
    leaving link1 a 1 um edge at each corner before the vertex; GEOS's buffers drop a vertex that
    close to its neighbours' line, so the opening took a 46 mm wedge off the 50 mm wide link and
    min_web refused the design: "0.200 mm where at least 0.5 mm is needed"."""
    lam = _build(_one_joint_outline([[0, -20], [50.501, -21], [100, -20], [100, 20], [50.501, 21], [0, 20]],
                                    ([50, -5], [50, 5]), 80.0))
    ring = shapely.get_coordinates(lam.linkage.link("link1").polygon.exterior)
    edges = np.linalg.norm(np.diff(ring, axis=0), axis=1)
    assert edges.min() > 1.0, "link1 keeps a micro-edge at its corner by the gap"
    assert {(50.501, -21.0), (50.501, 21.0)} <= {(float(x), float(y)) for x, y in ring}  # its corners: the vertices


def test_a_gap_beside_a_slanted_edge_runs_out_past_the_outline_at_both_ends():
    """An oblique axis across an edge slanting 1.7 deg. The piece of the gap beyond the outline
    at the bottom was made by another overlay than the gap inside it and met it only to round-off
    (1e-14 mm apart at one corner); the union left the two apart, the old code kept the larger,
    and the gap stopped on the slanted edge (in a larger design, the moat then left a zero-width
    spike of cut-out along that edge)."""
    lam = _build(_one_joint_outline(
        [[0, -20.7453], [58.3992, -22.5112], [120, -22.5112], [120, 22.5112], [58.3992, 22.5112], [0, 20.7453]],
        ([55.8771, -6.6588], [56.1096, 6.6588]), 90.0))
    joint = lam.linkage.joint("j1")
    beyond = [p for p in polygons(joint.gap.difference(lam.linkage.outline)) if p.area > 1e-6]
    assert len(beyond) == 2, "the gap does not run out past the outline at both ends"
    for piece in beyond:  # each runs on 2 mm past the outline, the gap's full width
        assert piece.area == pytest.approx(joint.spec.gap_mm * (joint.spec.gap_mm + 1.0), rel=0.05)


def test_adhesive_left_at_a_corner_between_two_faces_tube_zones_is_cut_with_them():
    """The top face's mouths on the base's end, the bottom's on its side (a 46 x 38 mm base, 2.4 mm
    tubes). Every adhesive layer is cut away under both faces' tube zones; the old cut left a
    wedge of adhesive between the last zones at the corner, and min_web failed it: 0.36 mm where
    0.5 is needed. The wedge now goes with the zones, and nothing more than slivers does."""
    data = chain_data(4)
    data["ports"] = {"tube_od_mm": 2.4, "face_clearance_mm": 1.5}
    data["linkage"]["chain"]["base"].update(length_mm=46, width_mm=38)
    lam = _build(data)
    each = [c.tube_zone for c in lam.channels if c.tube_zone is not None]
    zones = shapely.union_all(each)
    adhesives = [layer for layer in lam.design.layers if layer.role == "adhesive"]
    merge = ZONE_MERGE_WEBS * max(lam.design.material_of(layer).rules.min_web_mm for layer in adhesives)  # cut as one
    hulls = shapely.union_all([a.union(b).convex_hull for a in each for b in each if a is not b and a.distance(b) < merge])
    faces = {c.face for c in lam.channels}
    assert faces == {"top", "bottom"}
    for layer in adhesives:
        kept = lam.material[layer.name]
        assert kept.intersection(zones).area < 1e-9, f"{layer.name}: adhesive under a tube zone"
        corner = shapely.Point(lam.linkage.outline.bounds[0], lam.linkage.outline.bounds[1])
        assert kept.distance(corner) > 0.5, f"{layer.name}: adhesive left in the corner beside the zones"
    # away from the zones every adhesive layer keeps what it kept before: the cut stays local
    interiors = shapely.union_all([layout.pouch_interior for layout in lam.layouts.values()])
    links = shapely.union_all([link.polygon for link in lam.linkage.links])
    far = links.difference(interiors).difference(zones.union(hulls).buffer(1.0)).difference(bottom_windows(lam.layouts))
    for layer in adhesives:
        assert far.difference(lam.material[layer.name]).area < 1e-6, f"{layer.name} lost adhesive away from the zones"


def _generated_chain_9192() -> dict[str, Any]:
    """``random_design_data(random.Random(9192), "chain")`` as it was drawn (a five-joint chain
    bending left and right, 2.94 mm moat, 0.82 mm bridges)."""
    def joint(name: str, gap: float, length: float, width: float, seal: float, **axis: float) -> dict[str, Any]:
        return {"name": name, "gap_mm": gap,
                "pouch": {"length_mm": length, "width_mm": width, "seal_margin_mm": seal}, **axis}

    links = [
        _link("link1", 53.28, joint("j1", 1.01, 10.69, 8.32, 1.19, axis_deg=68.42), width_mm=46.96),
        _link("link2", 55.76, joint("j2", 0.79, 10.01, 8.29, 1.29, axis_deg=124.68), width_mm=47.16, heading_deg=11.0),
        _link("link3", 85.8, joint("j3", 1.28, 11.8, 9.44, 1.98, axis_deg=63.98), width_mm=51.43, heading_deg=31.42),
        _link("link4", 48.42, joint("j4", 1.98, 10.03, 9.23, 1.92), width_mm=47.79, heading_deg=36.42),
        _link("link5", 50.78, joint("j5", 0.78, 10.11, 8.44, 1.35, axis_deg=117.5), width_mm=37.5, heading_deg=-28.61),
    ]
    data = _chain({"length_mm": 82.27, "width_mm": 58.57}, *links)
    data.update(stack="thesis", channels={"width_mm": 1.13, "min_bond_mm": 1.03},
                ports={"style": "edge", "tube_od_mm": 2.0, "pad_margin_mm": 0.94, "face_clearance_mm": 1.11,
                       "barb_flange_mm": 3.15},
                fixtures={"moat_mm": 2.94, "bridge_width_mm": 0.82, "frame_margin_mm": 11.93})
    return data


def test_no_bridge_ends_across_a_corner_of_the_moat():
    """Generated chain seed 9192: link4's second bridge ended where the moat of the next link's
    edge, across j4's gap, meets link4's own at a corner. The tab kept a 0.03 mm tooth of moat at
    its far corner and the bridges rule failed it: "0.04 mm wide, 0.5 mm needed". Every link is
    now held by two tabs, each a web wide all the way across the moat."""
    lam = _build(_generated_chain_9192())
    moat = moat_outer(lam.design, lam.linkage.outline)
    corners = shapely.points(shapely.get_coordinates(moat.exterior))
    held: dict[str, int] = {}
    for bridge in lam.bridges:
        assert not shapely.intersects(bridge, corners).any(), "a bridge straddles a corner of the moat's edge"
        for link in lam.linkage.links:
            held[link.name] = held.get(link.name, 0) + (bridge.intersection(link.polygon).area > 1e-9)
    assert all(n == lam.design.fixtures.bridges_per_link for n in held.values()), held
