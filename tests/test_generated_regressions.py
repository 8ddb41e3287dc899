"""Generated designs the benchmark (``bench/generated.py 500 --seed S --build``) found failing
their own rules or refused for a micrometre; each is kept here as it was drawn
(``tests/designs/generated_regressions.json``, keyed by its seed), so a change to
:mod:`laminate.random_designs` cannot lose it. Each now builds, keeps every geometry invariant
and passes every rule; the comment on each says what the old layout did with it and the test
measures that spot. The wall helpers behind two of them are checked on small walls too.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

from invariants import check_laminate
from laminate.design.spec import design_from_data
from laminate.layout.base.walls import GEOS_SIMPLIFY, band, offsets_of, without_shallow_corners
from laminate.layout.build import build_laminate
from laminate.layout.layers.bridges import _corners, moat_outer
from laminate.layout.layers.paths import Laminate
from laminate.rules import run_rules
from laminate.rules.widths import narrowest_widths, width_resolution

DRAWN: dict[str, dict[str, Any]] = json.loads((Path(__file__).parent / "designs" / "generated_regressions.json").read_text())


def _build(seed: int) -> Laminate:
    laminate = build_laminate(design_from_data(DRAWN[str(seed)], f"<seed {seed}>"))
    check_laminate(laminate)
    failed = [f"{r.rule}: {r.message} ({r.where})" for r in run_rules(laminate) if r.status == "fail"]
    assert not failed, failed
    return laminate


def _rule(laminate: Laminate, name: str):
    return {r.rule: r for r in run_rules(laminate)}[name]


def test_release_clearance_at_the_schema_least_bond_is_exact():
    """Chain 9285, ``min_bond_mm`` 0.9 (the least the schema takes): the base a hair wider than
    link 1 turns the wall by 0.01 deg. GEOS put the lane's vertex there at an offset segment's
    end instead of its mitre, 2.4e-8 mm inside the bond, and release_clearance failed it at
    0.3999999764 mm where 0.4 is needed. The vertex is now on the mitre: the rule reads 0.4."""
    lam = _build(9285)
    result = _rule(lam, "release_clearance")
    assert result.value >= result.limit - 1e-12, result


def test_no_bridge_stands_a_hair_beside_a_corner_of_the_moat():
    """Chain 31779: link 2's bridge stood 0.09 mm beside the corner where link 1's moat meets
    link 2's, and the pocket of moat between them failed min_cut_feature (0.285 mm, 0.3 mm
    needed). Every bridge now keeps the core's smallest cut feature from each moat corner."""
    lam = _build(31779)
    corners = _corners(moat_outer(lam.design, lam.linkage.outline))
    rigid = next(layer for layer in lam.design.layers if layer.role == "rigid")
    least = lam.design.material_of(rigid).rules.min_cut_feature_mm
    assert min(float(bridge.distance(corners)) for bridge in lam.bridges) >= least
    result = _rule(lam, "min_cut_feature")
    assert result.value >= result.limit, result


def test_a_lane_just_below_its_pouch_enters_it_at_full_width():
    """Chain 31785: j2's lane ran 0.075 mm below the height its channel rises to inside the
    pouch; the rise ended in a flat cap across the run below it, GEOS's buffer cut a notch
    there, and the channel was drawn 0.85 mm wide for 1.55 mm (a 0.35 mm passage). Every
    channel is now as wide as asked all along."""
    lam = _build(31785)
    width = lam.design.channels.width_mm
    widths = narrowest_widths([c.polygon for c in lam.channels], 10.0 * width)
    assert widths.min() >= width - width_resolution(10.0 * width)


def test_channels_past_a_short_step_of_their_wall_keep_their_pitch():
    """Tree 52438, ten joints on a 354 mm hub: below j8 the wall of the bundle to the left arm
    steps 0.04 mm down to the hub's edge. GEOS dropped the step from the farther offsets and
    kept it with its mitre in the nearer, so j6's channel reached within 1.92 mm of j5's at a
    2.2 mm pitch and channel_clearance failed (0.163 mm, 0.3 mm needed)."""
    lam = _build(52438)
    bond = lam.design.channels.min_bond_mm
    by_joint = {c.joint: c for c in lam.channels if c.face == "top"}
    for a, b in (("j5", "j6"), ("j6", "j7"), ("j4", "j5")):
        assert by_joint[a].polygon.distance(by_joint[b].polygon) >= bond - 1e-6, (a, b)


def test_a_channel_beside_a_micrometre_step_keeps_its_edge_bond():
    """Tree 9250, a stem-based hub of four arms: where an earlier bundle's band met the hub's
    edge 2.4 um beside an arm's corner, j8's channel followed the step and its buffer cut it
    off toward the edge; the layout refused the design, "0.01 mm too close to the edge". It
    now builds, every channel a bond from every edge but its own mouth's."""
    lam = _build(9250)
    outline = lam.linkage.outline
    bond = lam.design.channels.min_bond_mm
    for c in (c for c in lam.channels if c.joint == "j8"):
        away = outline.exterior.difference(c.port.buffer(bond))
        assert c.polygon.intersection(outline).distance(away) >= bond - 1e-5


# --- the wall helpers -----------------------------------------------------------------------


def _distance_to_line(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = (b - a) / np.linalg.norm(b - a)
    return float(abs((point[0] - a[0]) * d[1] - (point[1] - a[1]) * d[0]))


@pytest.mark.parametrize("turn_deg", [0.001, 0.01, 0.05])
def test_an_offset_at_a_tiny_turn_of_the_wall_is_its_distance_from_both_segments(turn_deg):
    """A wall turning by a hundredth of a degree (away from the part, so the offset's vertex is a
    mitre): the vertex is the distance from both segments' lines, to round-off."""
    angle = np.radians(turn_deg)
    a, v = np.array([0.0, 19.53]), np.array([65.51, 19.485])
    heading = np.arctan2(*(v - a)[::-1]) + angle
    b = v + 87.0 * np.array([np.cos(heading), np.sin(heading)])
    walk = LineString([a, v, b])
    for d, curve in zip((1.655, 3.855), offsets_of(walk, [1.655, 3.855]), strict=True):
        inner = shapely.get_coordinates(curve)[1]
        assert _distance_to_line(inner, a, v) == pytest.approx(d, abs=1e-12)
        assert _distance_to_line(inner, v, b) == pytest.approx(d, abs=1e-12)


def test_offsets_past_a_short_step_are_one_wall_apart():
    """A wall rising 4.4 deg then stepping 0.04 mm down to a long edge (the part above): after
    its shallow corners go, the offsets at every lane of a five-channel bundle are a pitch apart,
    each at least its distance from the original wall, and inside the bundle's band."""
    wall = LineString([(17.0, -174.84), (-23.903, -171.694), (-23.906, -171.733), (-176.9, -171.733)])
    pitch, first = 2.2, 1.57
    distances = [first + k * pitch for k in range(5)]
    clean = without_shallow_corners(wall, 5 * pitch)
    assert len(clean.coords) == 3  # the step's corner into the part is cut off
    curves = offsets_of(clean, distances)
    for near, far in itertools.pairwise(curves):
        assert near.distance(far) >= pitch - 1e-9
    for curve, d in zip(curves, distances, strict=True):
        assert curve.distance(wall) >= d - 1e-9
    assert band(clean, 5 * pitch).buffer(1e-9).covers(shapely.union_all(curves))


def test_only_the_corners_of_steps_geos_drops_are_cut():
    """A step deeper than 1 % of the reach stays, and so does a shallow corner between long edges
    (the ports' rows stand along those); of a shallow step, the corner of the part goes (into
    the part) and the other stays (cutting it would move the wall out of the part)."""
    deep = LineString([(0.0, 0.0), (10.0, 0.0), (10.0, -1.0), (20.0, -1.0)])  # a 1 mm step down, the part below
    assert without_shallow_corners(deep, 50.0).equals(deep)
    assert len(without_shallow_corners(deep, 1.0 / GEOS_SIMPLIFY + 1.0).coords) == 3
    long_corner = LineString([(0.0, 0.0), (10.0, 0.001), (20.0, 0.0)])
    assert without_shallow_corners(long_corner, 50.0).equals(long_corner)
    down = LineString([(0.0, 0.0), (10.0, 0.0), (10.0, -0.001), (20.0, -0.001)])  # its first corner the part's
    assert without_shallow_corners(down, 50.0).equals(LineString([(0.0, 0.0), (10.0, -0.001), (20.0, -0.001)]))
    up = LineString([(0.0, 0.0), (10.0, 0.0), (10.0, 0.001), (20.0, 0.001)])  # its second corner the part's
    assert without_shallow_corners(up, 50.0).equals(LineString([(0.0, 0.0), (10.0, 0.0), (20.0, 0.001)]))
