"""The URDF written by the build: loads in Pinocchio and yourdfpy and is the same robot as the
directly built model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh
import yourdfpy

from kinematics.robot.chain import build_chain
from kinematics.robot.inertia import link_solids
from kinematics.robot.urdf import fmt, write_robot
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    laminate = build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml"))
    out = tmp_path_factory.mktemp("build")
    write_robot(laminate, out)
    return laminate, build_chain(laminate), out / "robot"


def test_files_are_where_the_urdf_says(built):
    _laminate, chain, robot = built
    assert (robot / "robot.urdf").is_file()
    text = (robot / "robot.urdf").read_text()
    for link in chain.link_names:
        assert (robot / "meshes" / f"{link}.stl").is_file()
        assert f'filename="meshes/{link}.stl"' in text


def test_pinocchio_from_urdf_is_the_same_robot(built):
    _, chain, robot = built
    model = pin.buildModelFromUrdf(str(robot / "robot.urdf"))
    direct = chain.model
    assert model.nq == direct.nq == 3
    assert list(model.names) == list(direct.names)
    assert np.array_equal(model.lowerPositionLimit, direct.lowerPositionLimit)
    assert np.array_equal(model.upperPositionLimit, direct.upperPositionLimit)
    d_urdf, d_direct = model.createData(), direct.createData()
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(chain.lower_rad, chain.upper_rad)
        v, a = rng.normal(size=3), rng.normal(size=3)
        pin.framesForwardKinematics(model, d_urdf, q)
        pin.framesForwardKinematics(direct, d_direct, q)
        for name in chain.link_names + chain.joint_names + (chain.end_effector_frame,):
            got = d_urdf.oMf[model.getFrameId(name)]
            want = d_direct.oMf[direct.getFrameId(name)]
            assert np.allclose(got.homogeneous, want.homogeneous, atol=1e-14), name
        m_urdf, m_direct = pin.crba(model, d_urdf, q), pin.crba(direct, d_direct, q)
        assert np.allclose(m_urdf, m_direct, rtol=1e-12, atol=1e-12 * np.abs(m_direct).max())
        tau_urdf = pin.rnea(model, d_urdf, q, v, a)
        tau_direct = pin.rnea(direct, d_direct, q, v, a)
        assert np.allclose(tau_urdf, tau_direct, rtol=1e-12, atol=1e-12 * np.abs(tau_direct).max())
        # and the dynamics are not trivially zero
        assert np.abs(tau_direct).max() > 0 and np.linalg.eigvalsh(m_direct).min() > 0


def test_yourdfpy_agrees_on_the_tip_pose(built):
    _, chain, robot = built
    urdf = yourdfpy.URDF.load(str(robot / "robot.urdf"), mesh_dir=str(robot))
    assert sorted(urdf.actuated_joint_names) == sorted(chain.joint_names)
    assert len(urdf.scene.geometry) == len(chain.link_names)  # every mesh found and read
    data = chain.data()
    rng = np.random.default_rng(9)
    for _ in range(10):
        q = rng.uniform(chain.lower_rad, chain.upper_rad)
        urdf.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
        tip = urdf.get_transform(chain.end_effector_frame, "base")
        pin.framesForwardKinematics(chain.model, data, q)
        assert np.allclose(tip, data.oMf[chain.frame_id(chain.end_effector_frame)].homogeneous, atol=1e-12)


def test_link_meshes_hold_the_link_material(built):
    laminate, chain, robot = built
    solids = link_solids(laminate)
    for link in chain.link_names:
        mesh = trimesh.load_mesh(robot / "meshes" / f"{link}.stl")
        volume = sum(s.region.area * 1e-6 * s.thickness_m for s in solids[link])
        assert abs(mesh.volume / volume - 1) < 1e-4  # STL stores float32 vertices
        # placed in the link frame: back in the world it covers the rigid piece
        world = mesh.copy()
        world.apply_transform(chain.link_placements[link].homogeneous)
        minx, miny, maxx, maxy = laminate.linkage.link(link).polygon.bounds
        lo, hi = world.bounds
        assert lo[0] <= minx * 1e-3 + 1e-6 and hi[0] >= maxx * 1e-3 - 1e-6
        assert lo[1] <= miny * 1e-3 + 1e-6 and hi[1] >= maxy * 1e-3 - 1e-6


def test_urdf_bytes_are_deterministic(built, tmp_path):
    laminate, _, robot = built
    write_robot(laminate, tmp_path)
    for path in [robot / "robot.urdf", *sorted((robot / "meshes").iterdir())]:
        again = tmp_path / "robot" / path.relative_to(robot)
        assert again.read_bytes() == path.read_bytes(), path.name


def test_float_format_round_trips():
    for x in (0.0, -0.0, 1.0, -2.5, 1e-25, 0.1 + 0.2, 123456.789e-9, -np.pi):
        text = fmt(x)
        assert float(text) == x and text != "-0"
    assert fmt(-0.0) == "0" and fmt(3.0) == "3"


def test_a_tree_keeps_its_joint_order_through_the_urdf(tmp_path):
    from laminate.design.spec import design_from_data

    pouch = {"length_mm": 8, "width_mm": 9}

    def joint(name, x0, x1):
        return {"name": name, "gap_mm": 1.0, "pouch": pouch, "axis": {"from_mm": [x0, -30], "to_mm": [x1, 30]}}

    # the base in the middle, a branch of two links on each side; siblings listed out of
    # alphabetical order (the base 60 mm long for its 4 ports per face at the default pitch)
    design = design_from_data({"name": "tree", "linkage": {"outline": {
        "points_mm": [[0, -20], [240, -20], [240, 20], [0, 20]],
        "links": [{"name": n, "at_mm": [x, 0]} for n, x in (("a", 10), ("b", 70), ("mid", 120), ("c", 170), ("d", 230))],
        "base": "mid",
        "joints": [joint("zz", 155, 155), joint("jb", 95, 95), joint("aa", 200, 200), joint("ja", 40, 45)],
    }}})
    laminate = build_laminate(design)
    chain = build_chain(laminate)
    write_robot(laminate, tmp_path)
    model = pin.buildModelFromUrdf(str(tmp_path / "robot" / "robot.urdf"))
    assert list(model.names)[1:] == list(chain.joint_names)
    assert [chain.model.names[chain.model.parents[i]] for i in range(1, 5)] == ["universe", "jb", "universe", "zz"]
    d_urdf, d_direct = model.createData(), chain.data()
    q = np.array([0.3, -0.8, 0.5, 1.1])
    pin.framesForwardKinematics(model, d_urdf, q)
    pin.framesForwardKinematics(chain.model, d_direct, q)
    for name in chain.link_names + (chain.end_effector_frame,):
        assert np.allclose(d_urdf.oMf[model.getFrameId(name)].homogeneous, d_direct.oMf[chain.frame_id(name)].homogeneous,
                           atol=1e-14)
    assert np.allclose(pin.crba(model, d_urdf, q), pin.crba(chain.model, d_direct, q), rtol=1e-12, atol=1e-20)
    assert abs(sum(chain.link_masses_kg.values()) - sum(i.mass for i in model.inertias)) < 1e-15
