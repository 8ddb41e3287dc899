"""Ports on any free edge of the port link, read back from the written files: a hub with arms
on three or four sides has its mouths on the edge (or piece of edge) no joint touches; ports
that fit on no one edge are spread over several, each row behind its own joints; a hub that
holds them nowhere is refused with every edge tried, its length, and what would hold them;
``ports.side_at_mm`` picks any edge."""

from __future__ import annotations

import copy
import itertools
import random
import re
from typing import Any

import pytest
import shapely
from shapely.geometry import LineString, Polygon, box

from design_examples import chain_data
from invariants import check_laminate
from laminate.design.errors import DesignError
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate
from laminate.whatif.laid_out import laid_out
from random_designs import random_tree
from test_ports import _mouths, _written, check_edge_ports

# Arms of the hubs below: (side, from, to) along the side, mm; each arm 40 mm long, one joint
# 10 mm out from the hub (a second 28 mm further out with two joints per arm).
Arm = tuple[str, float, float]


def _hub(width: float, height: float, arms: list[Arm], joints_per_arm: int = 1) -> dict[str, Any]:
    """A rectangular hub (the base) from (0, 0) to (width, height) mm with straight arms."""
    length = 14.0 + 28.0 * joints_per_arm
    pieces = [box(0, 0, width, height)]
    links: list[dict[str, Any]] = [{"name": "hub", "at_mm": [width / 2, height / 2]}]
    joints = []
    for side, lo, hi in arms:
        place = {
            "top": (lambda d, s: (s, height + d)), "bottom": (lambda d, s: (s, -d)),
            "right": (lambda d, s: (width + d, s)), "left": (lambda d, s: (-d, s)),
        }[side]
        corners = [place(0.0, lo), place(length, hi)]
        (x0, y0), (x1, y1) = corners
        pieces.append(box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)))
        for i in range(joints_per_arm):
            d = 10.0 + 28.0 * i
            name = f"{side}{i + 1}"
            joints.append({"name": f"j_{name}", "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 9},
                           "axis": {"from_mm": list(place(d, lo - 3.0)), "to_mm": list(place(d, hi + 3.0))}})
            links.append({"name": name, "at_mm": list(place(d + 14.0, (lo + hi) / 2))})
    outline = shapely.simplify(shapely.union_all(pieces), 0.0)
    assert isinstance(outline, Polygon)
    points = [[round(x, 4), round(y, 4)] for x, y in list(outline.exterior.coords)[:-1]]
    return {"name": "hub", "linkage": {"outline": {"points_mm": points, "base": "hub", "links": links, "joints": joints}}}


def _mouth_edges(laminate: Laminate, tmp_path) -> set[tuple[float, ...]]:
    """The straight edges of the outline the mouths of either face cross in the written pouch
    files (each as its ends, rounded to 0.1 mm), after checking the mouths a tube fits."""
    return set().union(*_face_edges(laminate, tmp_path).values())


def test_a_hub_with_arms_on_three_sides_has_its_mouths_on_its_free_edge(tmp_path):
    """The issue's hub: the arm on top stands 11.4 mm from the left corner, whose 56.9 mm left
    side no joint touches; every mouth of both faces crosses that side."""
    data = _hub(60.0, 56.9, [("top", 11.4, 41.4), ("right", 20.0, 50.0), ("bottom", 20.0, 50.0)])
    laminate = build_laminate(design_from_data(data))
    check_laminate(laminate)
    assert _mouth_edges(laminate, tmp_path) == {(0.0, 0.0, 0.0, 56.9)}


def test_a_hub_with_arms_on_four_sides_has_its_mouths_on_the_free_piece_of_a_side(tmp_path):
    """Four arms; every piece of side beside them is 12-21 mm long but the 54 mm of the left side
    above its arm, where the mouths go."""
    arms = [("top", 15.0, 45.0), ("right", 15.0, 75.0), ("bottom", 15.0, 45.0), ("left", 12.0, 42.0)]
    laminate = build_laminate(design_from_data(_hub(60.0, 96.0, arms)))
    check_laminate(laminate)
    assert _mouth_edges(laminate, tmp_path) == {(0.0, 42.0, 0.0, 96.0)}


def test_ports_that_fit_on_no_one_edge_are_spread_over_two(tmp_path):
    """Six joints, two per arm: twelve mouths fit on no one edge (the free side takes eight),
    so the bottom arm's four stand on the piece of the right side below the right arm, their
    channels running to it without passing another arm."""
    data = _hub(80.0, 56.9, [("top", 11.4, 41.4), ("right", 20.0, 50.0), ("bottom", 20.0, 50.0)], joints_per_arm=2)
    laminate = build_laminate(design_from_data(data))
    check_laminate(laminate)
    assert _mouth_edges(laminate, tmp_path) == {(0.0, 0.0, 0.0, 56.9), (80.0, 0.0, 80.0, 20.0)}
    right = {c.joint for c in laminate.channels if c.port_centre[0] > 79.0}
    assert right == {"j_bottom1", "j_bottom2"}


def test_ports_that_fit_nowhere_list_every_edge_tried_and_what_would_hold_them():
    """The same hub 60 mm wide: no edge or edges hold its mouths. The message lists the edges
    with their lengths and names barb pads, which then build."""
    data = _hub(60.0, 56.9, [("top", 11.4, 41.4), ("right", 20.0, 50.0), ("bottom", 20.0, 50.0)], joints_per_arm=2)
    with pytest.raises(DesignError) as refused:
        laid_out(design_from_data(data))
    text = str(refused.value)
    assert "link 'hub' has no room for its 6 port(s) per face" in text
    with pytest.raises(DesignError) as bare:  # the layout alone refuses; the what-if names the fixes
        build_laminate(design_from_data(data))
    assert "`ports: {style: barb}`" not in str(bare.value) and str(bare.value).split("; edges tried")[0] in text
    assert "(0.0, 56.9) to (0.0, 0.0) mm (56.9 mm)" in text  # the free side, walked back
    tried = re.findall(r"\(([-0-9.]+), ([-0-9.]+)\) to \(([-0-9.]+), ([-0-9.]+)\) mm \(([0-9.]+) mm\)", text)
    assert len(tried) >= 6
    for x0, y0, x1, y1, length in tried:
        assert float(length) == pytest.approx(((float(x1) - float(x0)) ** 2 + (float(y1) - float(y0)) ** 2) ** 0.5, abs=0.15)
    assert "`ports: {style: barb}`" in text
    barb = copy.deepcopy(data)
    barb["ports"] = {"style": "barb"}
    check_laminate(build_laminate(design_from_data(barb)))


@pytest.mark.parametrize(("at", "edge"), [
    ((90.0, 15.0), (90.0, 0.0, 90.0, 30.0)),
    ((70.0, 0.0), (50.0, 0.0, 90.0, 0.0)),
    ((70.0, 67.0), (41.4, 66.9, 90.0, 66.9)),
])
def test_side_at_mm_puts_the_mouths_on_any_edge_of_the_port_link(at, edge, tmp_path):
    """Pieces of the right, bottom and top sides, each behind a different joint: the mouths go
    on the one nearest ``side_at_mm``."""
    data = _hub(90.0, 66.9, [("top", 11.4, 41.4), ("right", 30.0, 60.0), ("bottom", 20.0, 50.0)])
    data["ports"] = {"side_at_mm": list(at)}
    laminate = build_laminate(design_from_data(data))
    check_laminate(laminate)
    assert _mouth_edges(laminate, tmp_path) == {edge}


def _face_edges(laminate: Laminate, tmp_path) -> dict[str, set[tuple[float, ...]]]:
    """face -> the outline edges its mouths cross in its written pouch file."""
    cut = _written(laminate, tmp_path)
    check_edge_ports(laminate, cut)
    ring = laminate.linkage.outline.exterior.coords
    sides = [LineString(p) for p in itertools.pairwise(ring)]
    out: dict[str, set[tuple[float, ...]]] = {}
    for face, crossings in _mouths(laminate, cut).items():
        for mouth in crossings:
            middle = mouth.interpolate(0.5, normalized=True)
            side = min(sides, key=lambda s: s.distance(middle))
            assert side.distance(middle) < 0.2  # on the outline, less the kerf
            out.setdefault(face, set()).add(tuple(round(c, 1) + 0.0 for xy in sorted(side.coords) for c in xy))
    return out


def test_a_row_too_long_for_any_edge_puts_the_top_and_bottom_faces_on_two_edges(tmp_path):
    """Four joints with 2.4 mm tubes a 1.5 mm clearance apart: the eight mouths need more than
    the base's 40 mm end; the top face's four fit there, the bottom's go on the base's 46 mm side. A
    base 42 mm wide takes both faces on its end."""
    data = chain_data(4)
    data["ports"] = {"tube_od_mm": 2.4, "face_clearance_mm": 1.5}
    base = data["linkage"]["chain"]["base"]
    base.update(length_mm=46.0, width_mm=40.0)
    laminate = build_laminate(design_from_data(data))
    check_laminate(laminate)
    assert _face_edges(laminate, tmp_path / "split") == {"top": {(0.0, -20.0, 0.0, 20.0)}, "bottom": {(0.0, -20.0, 46.0, -20.0)}}
    base["width_mm"] = 42.0
    wide = build_laminate(design_from_data(data))
    assert _face_edges(wide, tmp_path / "wide") == {"top": {(0.0, -21.0, 0.0, 21.0)}, "bottom": {(0.0, -21.0, 0.0, 21.0)}}


@pytest.mark.parametrize("n_arms", [3, 4])
@pytest.mark.parametrize("seed", range(3))
def test_generated_hubs_with_arms_in_their_corners_have_their_ports_on_an_edge_no_joint_touches(n_arms, seed):
    """Generated hubs (the base) with three or four arms standing in the hub's corners: they
    build, keep every invariant, and every port stands on an edge clear of every joint's gap."""
    data = random_tree(random.Random(seed), corner=True, n_arms=n_arms)
    laminate = build_laminate(design_from_data(data))
    check_laminate(laminate)
    gaps = shapely.union_all([joint.gap for joint in laminate.linkage.joints])
    for channel in laminate.channels:
        assert channel.port_edge is not None
        assert channel.port_edge.distance(gaps) > laminate.design.channels.min_bond_mm, (channel.joint, channel.face)
