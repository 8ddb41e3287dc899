"""Channel routing: every pouch reaches its own port and nothing else, with the bonds the design
asks for, on generated chains of 1 to 20 joints, heading changes, oblique axes, a tree and the
shipped designs; routes that cannot fit are located errors whose amounts are the real shortfall."""

from __future__ import annotations

import copy
import itertools
import re
from typing import Any

import numpy as np
import pytest
import shapely
import yaml
from shapely import affinity
from shapely.geometry import Polygon

from conftest import DESIGNS, laminate_for
from design_examples import chain_data, chain_design
from invariants import check_routing, lane_crossings, lines_of, systems
from laminate.design.errors import DesignError
from laminate.design.spec import design_from_data
from laminate.layout.base.port_sizes import FACE_LETTERS, LABEL_GAP_MM
from laminate.layout.base.shapes import rings
from laminate.layout.build import build_laminate
from laminate.layout.lanes.lanes import far_joints, lane_orders
from laminate.layout.layers.paths import Laminate, face_of_layer
from laminate.layout.regions.joint_regions import build_regions
from laminate.layout.routes.port_shapes import glyphs
from laminate.whatif.laid_out import laid_out

TOL_MM = 1e-6


@pytest.mark.parametrize("n", range(1, 21))
def test_routing_invariants_on_generated_chains(n):
    laminate = build_laminate(chain_design(n))
    check_routing(laminate)
    # a channel crosses every joint between its pouch and the base, inside the outline over the gap
    for c in laminate.channels:
        for joint in laminate.linkage.path_to_base(laminate.linkage.joint(c.joint).parent):
            assert c.polygon.intersects(joint.gap.intersection(laminate.linkage.outline)), (c.joint, joint.name)
        # and no other joint's gap
        crossed = {j.name for j in laminate.linkage.path_to_base(laminate.linkage.joint(c.joint).parent)}
        for joint in laminate.linkage.joints:
            if joint.name not in crossed and joint.name != c.joint:
                assert not c.polygon.intersects(joint.gap), (c.joint, joint.name)


@pytest.mark.parametrize("axis_deg", [70.0, 110.0])
def test_routing_invariants_with_axes_oblique_either_way(axis_deg):
    """Wide bundles at oblique axes leave the wall far from the joint's chord end, on either side."""
    data = chain_data(12)
    for link in data["linkage"]["chain"]["links"]:
        if "axis_deg" in link["joint"]:
            link["joint"]["axis_deg"] = axis_deg
    check_routing(build_laminate(design_from_data(data)))


@pytest.mark.parametrize("key", ["manipulator_3dof", "single_joint", "outline_oblique", "outline_three"])
def test_routing_invariants_on_shipped_and_outline_designs(key):
    check_routing(laminate_for(key))


def _turning_chain(n: int, at: int, heading_deg: float) -> dict[str, Any]:
    data = chain_data(n)
    link = data["linkage"]["chain"]["links"][at]
    link["heading_deg"] = heading_deg
    link["joint"].pop("axis_deg", None)  # the bisector default of a turning chain
    data["name"] = f"turning_{n}"
    return data


@pytest.mark.parametrize(("n", "at", "heading_deg"), [(4, 2, 30.0), (4, 2, -30.0), (5, 1, 25.0), (5, 1, -25.0)])
def test_routing_follows_heading_changes(n, at, heading_deg):
    """Turning left makes the wall concave at the joint, turning right convex: both keep the bond."""
    laminate = build_laminate(design_from_data(_turning_chain(n, at, heading_deg)))
    check_routing(laminate)


def _tree_data() -> dict[str, Any]:
    """A T: the base stem, a hub with two arms (a link with two child joints)."""
    joint = lambda name, a, b: {  # noqa: E731
        "name": name, "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 9}, "axis": {"from_mm": a, "to_mm": b},
    }
    return {
        "name": "tree",
        "linkage": {"outline": {
            "points_mm": [[0, -20], [60, -20], [60, -80], [100, -80], [100, 80], [60, 80], [60, 20], [0, 20]],
            "links": [
                {"name": "base", "at_mm": [10, 0]}, {"name": "hub", "at_mm": [70, 0]},
                {"name": "up", "at_mm": [80, 60]}, {"name": "down", "at_mm": [80, -60]},
            ],
            "base": "base",
            "joints": [joint("j0", [30, -20], [30, 20]), joint("ju", [60, 30], [100, 30]), joint("jd", [60, -30], [100, -30])],
        }},
    }


def _lane_orders(laminate: Laminate) -> dict[str, tuple[str, ...]]:
    regions = build_regions(laminate.design, laminate.linkage)
    return lane_orders(regions, far_joints(regions))


def test_routing_through_a_link_with_two_children():
    laminate = build_laminate(design_from_data(_tree_data()))
    check_routing(laminate)
    orders = _lane_orders(laminate)
    assert sorted(orders["j0"]) == ["jd", "ju"]  # both arms' channels cross the first joint
    assert [c.joint for c in laminate.channels if c.joint != "j0"]  # and reach their own pouches


def test_lanes_at_each_joint_are_the_channels_passing_it():
    laminate = laminate_for("chain_8")
    orders = _lane_orders(laminate)
    for joint in laminate.linkage.joints:
        lanes = lane_crossings(laminate, joint.name)
        assert len(lanes) == len(orders[joint.name]), joint.name
        pitch = laminate.design.channels.width_mm + laminate.design.channels.min_bond_mm
        # crossings along an oblique axis are further apart than the pitch, never closer
        assert all(b - a >= pitch - TOL_MM for a, b in itertools.pairwise(lanes)), joint.name


def test_routing_is_deterministic():
    first = build_laminate(chain_design(7))
    second = build_laminate(chain_design(7))
    assert [c.centreline.wkb for c in first.channels] == [c.centreline.wkb for c in second.channels]


@pytest.mark.parametrize("style", ["edge", "barb"])
def test_every_port_is_labelled_with_its_number_and_face_on_its_own_layer(style):
    data = yaml.safe_load((DESIGNS / "manipulator_3dof.yaml").read_text())
    data["ports"] = {"style": style}
    laminate = build_laminate(design_from_data(data))
    design = laminate.design
    regions = systems(laminate)
    base = laminate.linkage.link(design.port_link).polygon
    for layer in (s for s in design.layers if s.role == "pouch"):
        face = face_of_layer(design, layer.name)
        mine = laminate.channels_on(face)
        labels = [p for p in laminate.paths_of(layer.name, "mark") if p.kind == "label"]
        assert sorted({p.owner for p in labels}) == sorted(c.joint for c in mine)
        for c in mine:
            strokes_of = [Polygon(line) for line in lines_of(p for p in labels if p.owner == c.joint)]
            expected = glyphs(c.label_text())
            # the same glyph outlines, moved into place: the same rings, closed and valid
            assert sorted(round(m.area, 9) for m in strokes_of) == sorted(round(Polygon(r).area, 9) for r in rings(expected))
            assert all(m.is_valid and m.exterior.is_closed for m in strokes_of)
            strokes = shapely.union_all(strokes_of)
            assert c.label_text() == f"{c.number}{FACE_LETTERS[face]}"
            assert base.covers(strokes)
            assert strokes.distance(c.port) < LABEL_GAP_MM + 2 * design.channels.width_mm
            for (_, region_face), region in regions.items():  # a mark never scores a channel or a pouch of its face
                if region_face == face:
                    assert strokes.distance(region) > 0.1
            # read from the face it is on: the bottom's strokes are the top's mirrored
            assert _reads_forward(c.label, expected, mirrored=face == "bottom"), (c.joint, face)
        numbers = [c.number for c in mine]
        assert numbers == list(range(1, len(numbers) + 1))


def _reads_forward(strokes, expected, mirrored: bool) -> bool:
    """The strokes are the glyphs moved into place along a reading direction ``d`` with ``up``
    square to it; as the face is seen (from below for the bottom: x reversed) ``up`` is ``d``
    turned left (not mirrored) and ``d`` runs left to right, or upward."""
    pts = shapely.get_coordinates(strokes)
    x0, y0 = expected.bounds[:2]
    edge = next(b - a for a, b in itertools.pairwise(pts) if np.hypot(*(b - a)) > 1e-3)  # every stroke edge runs along d or up
    for side in (edge, np.array((-edge[1], edge[0]))):
        along = side / np.hypot(*side)
        for d, normal in itertools.product((along, -along), repeat=2):
            up = np.array((-normal[1], normal[0]))
            base = d * ((pts @ d).min() - x0) + up * ((pts @ up).min() - y0)
            placed = affinity.affine_transform(expected, [d[0], up[0], d[1], up[1], base[0], base[1]])
            if placed.symmetric_difference(strokes).area < 1e-6:
                mx = -1.0 if mirrored else 1.0
                d_seen, up_seen = (d[0] * mx, d[1]), (up[0] * mx, up[1])
                turned_left = d_seen[0] * up_seen[1] - d_seen[1] * up_seen[0] > 0
                forward = d_seen[0] > 1e-9 or (abs(d_seen[0]) <= 1e-9 and d_seen[1] > 0)
                return turned_left and forward
    return False


def test_fabrication_sheet_lists_which_label_is_which_joint_and_face():
    from export.fabrication import fabrication_text

    laminate = laminate_for("manipulator_3dof")
    text = fabrication_text(laminate)
    for c in laminate.channels:
        assert f"| {c.label_text()} | {c.joint} | {c.face} |" in text


def _narrow_chain() -> dict[str, Any]:
    data = chain_data(3)
    for link in data["linkage"]["chain"]["links"]:
        link.pop("width_mm", None)
        link["joint"].pop("axis_deg", None)
    data["linkage"]["chain"]["base"]["width_mm"] = 28.0
    data["channels"] = {"width_mm": 1.0}  # the widths below are counted in 1 mm channels
    return data


def _refusal(data: dict[str, Any], file: str = "<design>") -> str:
    """The error of a design that does not lay out, with its fixes (as ``laminate check`` gives it)."""
    with pytest.raises(DesignError) as err:
        laid_out(design_from_data(copy.deepcopy(data), file))
    return str(err.value)


# the first fix of a too narrow joint: "make link 'base' 1.50 mm wider (linkage.chain.base.width_mm: 29.5)"
WIDER = re.compile(r"link '([^']+)' ([0-9.]+) mm wider")
WIDTH_FIELD = re.compile(r"linkage\.chain\.(base|links\[(\d+)\])\.width_mm: ([0-9.]+)")


def _widths(message: str) -> list[tuple[tuple[str | int, ...], float]]:
    """(where in the chain, width) of each width field the message's first fix sets."""
    first = message.split(": make ", 1)[1].split("; or ", 1)[0]
    return [(("base",) if where == "base" else ("links", int(index)), float(width))
            for where, index, width in WIDTH_FIELD.findall(first)]


def _set_widths(data: dict[str, Any], message: str, less: float = 0.0) -> dict[str, Any]:
    """The chain with each width the message's first fix sets (less ``less``), mm."""
    changes = _widths(message)
    assert changes and WIDER.search(message), message
    out = copy.deepcopy(data)
    chain = out["linkage"]["chain"]
    for where, width in changes:
        target = chain["base"] if where == ("base",) else chain["links"][where[1]]
        target["width_mm"] = width - less
    return out


def _apply_widening(data: dict[str, Any], message: str) -> dict[str, Any]:
    """The chain with each link the message names set to the width it gives."""
    return _set_widths(data, message)


def test_channels_that_cannot_fit_name_the_joint_link_and_missing_width():
    data = _narrow_chain()
    text = _refusal(data, "narrow.yaml")
    # j1 carries two passing channels: 23.5 mm of pouch group + 2 lanes of 2 mm + a bond to
    # them + the edge bond on the far side
    assert "narrow.yaml" in text and "linkage.chain.links[0].joint" in text
    assert "joint 'j1' is too narrow" in text
    assert "links 'base' and 'link1'" in text
    assert "the 2 channel(s) passing to j3, j2" in text
    assert "1.50 mm missing along the axis" in text
    # the amount is the real shortfall: widen as the message says and the chain builds
    check_routing(build_laminate(design_from_data(_apply_widening(data, text))))


def test_channel_width_is_never_shrunk_to_fit():
    data = _narrow_chain()
    data["linkage"]["chain"]["base"]["width_mm"] = 29.5
    data["channels"] = {"width_mm": 1.2}
    text = _refusal(data)
    assert re.search(r"joint 'j1' is too narrow.*0\.40 mm missing", text), text
    check_routing(build_laminate(design_from_data(_apply_widening(data, text))))


@pytest.mark.parametrize("axis_deg", [None, 60.0, 120.0])
def test_a_too_narrow_joint_reports_the_widening_that_fits(axis_deg):
    """An oblique axis and a step: the width to add is found on the design, not guessed, and is
    the least that fits (0.05 mm less does not)."""
    data = chain_data(4)
    links = data["linkage"]["chain"]["links"]
    links[1]["width_mm"] = 26.0  # j2 needs 29.5 mm along a square axis
    if axis_deg is None:
        links[1]["joint"].pop("axis_deg", None)
    else:
        links[1]["joint"]["axis_deg"] = axis_deg
    text = _refusal(data)
    assert "joint 'j2' is too narrow" in text
    check_routing(build_laminate(design_from_data(_apply_widening(data, text))))
    short = _set_widths(data, text, less=0.05)
    with pytest.raises(DesignError):
        build_laminate(design_from_data(short))


def test_a_base_too_short_for_the_ports_is_a_located_error():
    data = chain_data(6)
    data["linkage"]["chain"]["base"]["length_mm"] = 20.0
    text = _refusal(data)
    assert "link 'base' has no room for its 6 port(s) per face" in text
    amounts = re.search(r"([0-9.]+) mm of length and ([0-9.]+) mm of width missing", text)
    assert amounts and float(amounts[2]) == 0.0, text
    fixed = copy.deepcopy(data)
    fixed["linkage"]["chain"]["base"]["length_mm"] += float(amounts[1])
    check_routing(build_laminate(design_from_data(fixed)))


def test_a_base_too_narrow_for_the_ports_reports_both_amounts():
    """A narrow base behind an oblique first axis: widening it slides the axis's end along the
    edge, so the length to add grows with the width to add; both are reported."""
    data = chain_data(8)
    # pads 5 mm across: the row, not the joints, sets the width (at an 8 mm pitch: at the default
    # 9.2 mm the staircase's growth with the width outruns the length the message predicts)
    data["ports"] = {"tube_od_mm": 3.0, "pitch_mm": 8.0}
    base = data["linkage"]["chain"]["base"]
    base["width_mm"] = 44.0
    for link in data["linkage"]["chain"]["links"]:
        link["width_mm"] = 44.0
    data["linkage"]["chain"]["links"][0]["joint"]["axis_deg"] = 60.0
    text = _refusal(data)
    amounts = re.search(r"([0-9.]+) mm of length and ([0-9.]+) mm of width missing", text)
    assert amounts and float(amounts[2]) > 0, text
    fixed = copy.deepcopy(data)
    fixed["linkage"]["chain"]["base"]["length_mm"] += float(amounts[1])
    fixed["linkage"]["chain"]["base"]["width_mm"] += float(amounts[2])
    check_routing(build_laminate(design_from_data(fixed)))


def _notched_mid(depth: float) -> dict[str, Any]:
    joint = lambda name, x: {  # noqa: E731
        "name": name, "gap_mm": 1.0, "pouch": {"length_mm": 8, "width_mm": 9}, "axis": {"from_mm": [x, 0], "to_mm": [x, 36]},
    }
    return {
        "name": "notched_mid",
        "linkage": {"outline": {
            "points_mm": [[0, 0], [60, 0], [60, depth], [64, depth], [64, 0], [130, 0], [130, 36], [0, 36]],
            "links": [{"name": "base", "at_mm": [10, 18]}, {"name": "mid", "at_mm": [75, 18]},
                      {"name": "tip", "at_mm": [120, 18]}],
            "base": "base",
            "joints": [joint("j1", 40), joint("j2", 90)],
        }},
        "channels": {"width_mm": 1.0},  # the shortfall below is counted for a 1 mm channel
    }


def test_a_link_too_narrow_between_joints_names_the_channel_link_and_shortfall():
    """A notch from the far side of a link leaves the wall-side channel 0.5 mm short of its bond."""
    text = _refusal(_notched_mid(33.5))
    assert "the channel of joint 'j2' does not fit in link 'mid'" in text
    assert "0.50 mm too close to the edge" in text
    # a notch that much shallower leaves the bond
    check_routing(build_laminate(design_from_data(_notched_mid(33.0))))
