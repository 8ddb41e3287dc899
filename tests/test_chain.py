"""The Pinocchio chain: kinematics against hand-computed rotations, Jacobians, IK, limits, and
masses and inertias against the layers (computed independently with trimesh)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import pytest
import shapely
import trimesh
from shapely.geometry import Polygon

from kinematics.robot.chain import build_chain
from kinematics.robot.inertia import link_cells
from kinematics.robot.kinematics import (
    frame_jacobian,
    frame_placement,
    sample_workspace,
    solve_ik,
    tip_position,
)
from laminate.design.spec import design_from_data, load_design
from laminate.joint_physics import lumped_parameters
from laminate.layout.base.shapes import polygons
from laminate.layout.build import build_laminate

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
POUCH = {"length_mm": 8, "width_mm": 9}


def rodrigues(axis: npt.ArrayLike, angle: float) -> np.ndarray:
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def outline_design(axis_angle_deg: float, identified: dict | None = None):
    """An 80 x 40 mm rectangle split by one axis line through its middle at ``axis_angle_deg``."""
    a = math.radians(axis_angle_deg)
    d = (math.cos(a), math.sin(a))
    joint = {"name": "j", "gap_mm": 1.0, "pouch": POUCH,
             "axis": {"from_mm": [40 - 30 * d[0], -30 * d[1]], "to_mm": [40 + 30 * d[0], 30 * d[1]]}}
    if identified:
        joint["identified"] = identified
    return design_from_data({
        "name": "one_joint",
        "linkage": {"outline": {
            "points_mm": [[0, -20], [80, -20], [80, 20], [0, 20]],
            "links": [{"name": "base", "at_mm": [8, 0]}, {"name": "arm", "at_mm": [72, 0]}],
            "base": "base",
            "joints": [joint],
        }},
    })


@pytest.fixture(scope="module")
def manipulator():
    laminate = build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml"))
    return laminate, build_chain(laminate)


def _world_point(chain, q, link, point_rest_m):
    """Where the material point at ``point_rest_m`` (world, flat) on ``link`` is at ``q``."""
    rest = chain.link_placements[link]
    return frame_placement(chain, q, link).act(rest.actInv(np.asarray(point_rest_m)))


@pytest.mark.parametrize("axis_angle_deg", [90.0, 60.0, 125.0, 45.0])
def test_single_joint_rotates_about_its_gap_line(axis_angle_deg):
    laminate = build_laminate(outline_design(axis_angle_deg))
    chain = build_chain(laminate)
    flat = laminate.linkage.joints[0]
    assert chain.link_names == ("base", "arm") and chain.joint_names == ("j",)
    origin = np.array([flat.origin[0], flat.origin[1], 0.0]) * 1e-3
    axis = np.array([flat.axis[0], flat.axis[1], 0.0])
    # the axis runs along the line given in the file
    a = math.radians(axis_angle_deg)
    assert abs(abs(axis @ [math.cos(a), math.sin(a), 0.0]) - 1.0) < 1e-12
    far = np.array([0.079, 0.019, 0.0])  # a corner of the child link, flat
    for q in (-1.2, -0.3, 0.4, 1.1):
        expected = origin + rodrigues(axis, q) @ (far - origin)
        got = _world_point(chain, np.array([q]), "arm", far)
        assert np.allclose(got, expected, atol=1e-13), (q, got, expected)
        rotation = frame_placement(chain, np.array([q]), "arm").rotation
        assert np.allclose(rotation, rodrigues(axis, q) @ chain.link_placements["arm"].rotation, atol=1e-13)
        # positive angles lift the child toward the top face
        assert np.sign(got[2]) == np.sign(q)
    # the base does not move
    assert np.allclose(frame_placement(chain, np.array([1.0]), "base").homogeneous, np.eye(4))
    # a one-joint Jacobian is still 6 x 1: the angular part is the axis itself
    jac = frame_jacobian(chain, np.array([0.3]), "arm")
    assert jac.shape == (6, 1) and np.allclose(jac[3:, 0], axis, atol=1e-15)


def test_chain_axis_direction_from_axis_deg():
    data = {
        "name": "oblique",
        "linkage": {"chain": {"base": {"length_mm": 40, "width_mm": 34}, "links": [
            {"name": "arm", "length_mm": 50, "joint": {"name": "j", "axis_deg": 60, "gap_mm": 1.0, "pouch": POUCH}},
        ]}},
    }
    chain = build_chain(build_laminate(design_from_data(data)))
    joint = chain.joints[0]
    assert abs(abs(np.dot(joint.axis, [math.cos(math.pi / 3), math.sin(math.pi / 3), 0])) - 1) < 1e-12
    origin = np.array(joint.origin_m)
    tip = np.array([0.09, 0.0, 0.0])  # the far end of the arm's centre line
    q = np.array([0.7])
    expected = origin + rodrigues(joint.axis, 0.7) @ (tip - origin)
    assert np.allclose(_world_point(chain, q, "arm", tip), expected, atol=1e-13)
    assert _world_point(chain, q, "arm", tip)[2] > 0


def test_manipulator_forward_kinematics_is_the_product_of_axis_rotations(manipulator):
    laminate, chain = manipulator
    flat = laminate.linkage
    rng = np.random.default_rng(7)
    ee_rest = np.array([flat.end_effector[0] * 1e-3, flat.end_effector[1] * 1e-3, 0.0])
    assert np.allclose(tip_position(chain, chain.neutral()), ee_rest, atol=1e-15)
    for _ in range(20):
        q = rng.uniform(chain.lower_rad, chain.upper_rad)
        for link in chain.link_names:
            # product of exponentials with the axes at rest: apply the joint nearest the link first
            path = list(reversed(flat.path_to_base(link)))  # base -> link
            point_rest = chain.link_placements[link].translation + [0.003, -0.002, 0.0001]
            p = point_rest.copy()
            rotation = chain.link_placements[link].rotation.copy()
            for joint in reversed(path):
                i = chain.joint_names.index(joint.name)
                o = np.array([joint.origin[0] * 1e-3, joint.origin[1] * 1e-3, 0.0])
                r = rodrigues([joint.axis[0], joint.axis[1], 0.0], q[i])
                p = o + r @ (p - o)
                rotation = r @ rotation
            assert np.allclose(_world_point(chain, q, link, point_rest), p, atol=1e-13)
            assert np.allclose(frame_placement(chain, q, link).rotation, rotation, atol=1e-13)
        # the end effector likewise
        p = ee_rest.copy()
        for joint in flat.path_to_base(chain.end_effector_link):
            i = chain.joint_names.index(joint.name)
            o = np.array([joint.origin[0] * 1e-3, joint.origin[1] * 1e-3, 0.0])
            p = o + rodrigues([joint.axis[0], joint.axis[1], 0.0], q[i]) @ (p - o)
        assert np.allclose(tip_position(chain, q), p, atol=1e-13)


def test_frames_for_every_link_joint_and_the_end_effector(manipulator):
    laminate, chain = manipulator
    names = set(chain.frame_names)
    assert {"base", "link1", "link2", "link3", "j1", "j2", "j3", "end_effector"} <= names
    # joint frames sit on the gap's centre line, on the rigid layer's mid-plane
    for flat in laminate.linkage.joints:
        placement = frame_placement(chain, chain.neutral(), flat.name)
        assert np.allclose(placement.translation, [flat.origin[0] * 1e-3, flat.origin[1] * 1e-3, 0.0], atol=1e-15)
        assert np.allclose(placement.rotation[:, 0], [flat.axis[0], flat.axis[1], 0.0], atol=1e-15)


def test_jacobians_match_finite_differences(manipulator):
    _, chain = manipulator
    rng = np.random.default_rng(3)
    h = 1e-6
    for frame in ("end_effector", "link2", "link3"):
        for _ in range(5):
            q = rng.uniform(chain.lower_rad, chain.upper_rad)
            jac = frame_jacobian(chain, q, frame, "world_aligned")
            assert jac.shape == (6, chain.nq)
            for i in range(chain.nq):
                dq = np.zeros(chain.nq)
                dq[i] = h
                plus, minus = frame_placement(chain, q + dq, frame), frame_placement(chain, q - dq, frame)
                linear = (plus.translation - minus.translation) / (2 * h)
                angular = pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)
                assert np.allclose(jac[:3, i], linear, atol=1e-8), (frame, i)
                assert np.allclose(jac[3:, i], angular, atol=1e-7), (frame, i)


def test_ik_reaches_reachable_targets_within_limits(manipulator):
    _, chain = manipulator
    qs, targets = sample_workspace(chain, 15, seed=11)
    for _q_true, target in zip(qs, targets, strict=True):
        result = solve_ik(chain, target, seed=1)
        assert result.success, result.message
        assert result.error_m <= 1e-6
        assert np.all(result.q >= chain.lower_rad) and np.all(result.q <= chain.upper_rad)
        assert np.linalg.norm(tip_position(chain, result.q) - target) <= 1e-6
        assert result.iterations > 0 and result.starts >= 1


def test_ik_refuses_unreachable_targets(manipulator):
    _, chain = manipulator
    far = np.array([0.5, 0.4, 0.3])
    result = solve_ik(chain, far)
    assert not result.success
    assert result.error_m > 0.3
    assert np.all(result.q >= chain.lower_rad) and np.all(result.q <= chain.upper_rad)
    assert np.isclose(result.error_m, np.linalg.norm(tip_position(chain, result.q) - far))
    assert "not reached" in result.message


def test_ik_respects_joint_limits():
    # limits of +-30 deg: a point the arm reaches only at 60 deg is out of reach
    chain = build_chain(build_laminate(outline_design(90.0, {"theta_min_deg": -30, "theta_max_deg": 30})))
    assert np.allclose(chain.lower_rad, [-math.pi / 6]) and np.allclose(chain.upper_rad, [math.pi / 6])
    target = tip_position(chain, np.array([math.radians(60)]))
    result = solve_ik(chain, target)
    assert not result.success
    assert math.isclose(result.q[0], math.pi / 6, abs_tol=1e-9)
    inside = tip_position(chain, np.array([math.radians(20)]))
    assert solve_ik(chain, inside).success


def test_limits_come_from_the_joint_design(manipulator):
    single = build_chain(build_laminate(load_design(DESIGNS / "single_joint.yaml")))
    assert np.allclose(single.lower_rad, [-math.pi / 2]) and np.allclose(single.upper_rad, [math.pi / 2])
    assert single.joints[0].limit_source == "identified"
    laminate, chain = manipulator
    for flat, joint in zip(laminate.linkage.joints, chain.joints, strict=True):
        lumped = lumped_parameters(laminate.design, flat.spec)
        assert (joint.lower_rad, joint.upper_rad) == (lumped.theta_min_rad, lumped.theta_max_rad)
        assert joint.lower_rad < 0 < joint.upper_rad
    assert np.array_equal(chain.model.lowerPositionLimit, chain.lower_rad)
    assert np.array_equal(chain.model.upperPositionLimit, chain.upper_rad)


# --- masses and inertias, computed here independently ---------------------------------------


def _heights(design):
    """Layer -> (bottom, top) m, z = 0 at the rigid mid-plane, and the sensor seat per face."""
    layers = design.layers
    r = [layer.role for layer in layers].index("rigid")
    t = [layer.thickness_mm * layer.plies * 1e-3 for layer in layers]
    z_top = [t[r] / 2 + sum(t[i + 1 : r]) + t[i] if i < r else None for i in range(len(layers))]
    out = {}
    for i, layer in enumerate(layers):
        if i < r:
            out[layer.name] = (z_top[i] - t[i], z_top[i])
        elif i == r:
            out[layer.name] = (-t[r] / 2, t[r] / 2)
        else:
            top = -t[r] / 2 - sum(t[r + 1 : i])
            out[layer.name] = (top - t[i], top)
    return out


def _prisms(region, z0, z1, density):
    meshes = []
    for p in polygons(region):
        m = trimesh.creation.extrude_polygon(shapely.affinity.scale(p, 1e-3, 1e-3, origin=(0, 0)), z1 - z0, engine="earcut")
        m.apply_translation([0, 0, z0])
        m.density = density
        meshes.append(m)
    return meshes


def _half_plane(joint, child_side: bool):
    big = 1e4
    far = big if child_side else -big
    pts = [joint.to_plane(-big, 0), joint.to_plane(big, 0), joint.to_plane(big, far), joint.to_plane(-big, far)]
    return Polygon(pts)


def _combined(meshes):
    mass = sum(m.mass for m in meshes)
    com = sum(m.mass * m.center_mass for m in meshes) / mass
    inertia = np.zeros((3, 3))
    for m in meshes:
        d = m.center_mass - com
        inertia += m.moment_inertia + m.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def test_masses_and_inertias_match_the_layers(manipulator):
    laminate, chain = manipulator
    design = laminate.design
    # total: area x thickness x density over the layers, plus the sensor packages
    expected_total = sum(
        laminate.material[layer.name].area * 1e-6 * layer.thickness_mm * layer.plies * 1e-3
        * design.material_of(layer).density_kg_m3
        for layer in design.layers
    )
    for (joint_name, _), pad in laminate.sensor_pads.items():
        s = design.sensor_of(laminate.linkage.joint(joint_name).spec)
        expected_total += pad.area * 1e-6 * s.thickness_mm * 1e-3 * s.density_kg_m3
    assert abs(chain.total_mass_kg / expected_total - 1) < 1e-9
    # the URDF-side totals agree with the Pinocchio model's bodies
    assert abs(sum(i.mass for i in chain.model.inertias) / expected_total - 1) < 1e-12

    heights = _heights(design)
    r = [layer.role for layer in design.layers].index("rigid")
    seat_top = max(heights[layer.name][1] for layer in design.layers[: r + 1] if layer.role != "pouch")
    seat_bottom = min(heights[layer.name][0] for layer in design.layers[r:] if layer.role != "pouch")
    flat = laminate.linkage
    for link in chain.link_names:
        # the link owns the outline between its joints' axis lines (true of this serial design)
        region = flat.outline
        for j in flat.joints:
            if j.child == link:
                region = region.intersection(_half_plane(j, True))
            if j.parent == link:
                region = region.intersection(_half_plane(j, False))
        assert abs(region.area - link_cells(laminate)[link].area) < 1e-6
        meshes = []
        for layer in design.layers:
            z0, z1 = heights[layer.name]
            meshes += _prisms(laminate.material[layer.name].intersection(region), z0, z1, design.material_of(layer).density_kg_m3)
        for (joint_name, face), pad in laminate.sensor_pads.items():
            s = design.sensor_of(flat.joint(joint_name).spec)
            t = s.thickness_mm * 1e-3
            z0, z1 = (seat_top, seat_top + t) if face == "top" else (seat_bottom - t, seat_bottom)
            part = pad.intersection(region)
            if part.area > 1e-9:
                meshes += _prisms(part, z0, z1, s.density_kg_m3)
        mass, com, inertia = _combined(meshes)
        world = chain.link_inertias[link].se3Action(chain.link_placements[link])
        assert abs(world.mass / mass - 1) < 1e-9, link
        assert np.allclose(world.lever, com, atol=1e-12), link
        assert np.allclose(world.inertia, inertia, rtol=0, atol=1e-9 * np.abs(inertia).max()), link
        # the FR4 share is exactly the rigid piece
        fr4 = design.layers[r]
        assert laminate.material[fr4.name].intersection(region).area == pytest.approx(flat.link(link).polygon.area, rel=1e-9)


def test_workspace_sampling_and_picture(manipulator, tmp_path):
    from PIL import Image

    from kinematics.view.workspace_plot import write_workspace_png

    laminate, chain = manipulator
    qs, points = sample_workspace(chain, 500, seed=2)
    assert np.all(qs >= chain.lower_rad) and np.all(qs <= chain.upper_rad)
    assert np.array_equal(points, sample_workspace(chain, 500, seed=2)[1])  # seeded
    # every sample is within the chain's reach of the first joint's axis point: the sum of the
    # (rigid) distances joint to joint to tip
    stops = [np.array(j.origin_m) for j in chain.joints] + [tip_position(chain, chain.neutral())]
    first = stops[0]
    reach = sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(stops))
    assert np.all(np.linalg.norm(points - first, axis=1) <= reach + 1e-12)
    assert points[:, 2].max() > 0.5 * reach and points[:, 2].min() < -0.5 * reach  # 3-D, both faces
    for folder in (tmp_path / "a", tmp_path / "b"):
        folder.mkdir()
        write_workspace_png(laminate, folder)
    png = (tmp_path / "a" / "workspace.png").read_bytes()
    assert png == (tmp_path / "b" / "workspace.png").read_bytes()
    image = Image.open(tmp_path / "a" / "workspace.png")
    assert "Software" not in image.info and image.width > 1000
