"""``robot/robot.xml``, the MJCF the build writes: it loads in MuJoCo as the same robot as the
Pinocchio chain, each pouch actuator is the pouch law, its limits are the simulator's end stops,
and driven with the pressures ``laminate simulate`` recorded it moves as the simulator did."""

from __future__ import annotations

import csv
import json
import random
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yaml
from typer.testing import CliRunner

from kinematics.plant.chain_dynamics import PASSIVE_DAMPING_NMS_PER_RAD
from kinematics.plant.pouch import JointParams, equivalent_damping, spring_torque
from kinematics.robot.chain import build_chain
from kinematics.robot.meshes import link_meshes
from kinematics.robot.mjcf import write_mjcf
from kinematics.robot.urdf import write_robot
from kinematics.sim.design_plant import chain_model
from kinematics.sim.robot_dynamics import robot_dynamics
from laminate.app.cli import app
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate
from random_designs import random_design_data

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
SHIPPED = ("manipulator_3dof", "single_joint")
GENERATED_SEEDS = (3, 11)  # random_design_data chains of 6 and 4 joints
NAMES = SHIPPED + tuple(f"gen{s}" for s in GENERATED_SEEDS)
runner = CliRunner()


def _design_file(name: str, folder: Path) -> Path:
    """A shipped design's file, or a generated chain (``gen<seed>``) written as YAML."""
    if not name.startswith("gen"):
        return DESIGNS / f"{name}.yaml"
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(random_design_data(random.Random(int(name[3:])), "chain")))
    return path


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    """Per design: its YAML file, its laminate and its ``robot/robot.xml``, written with the URDF
    and the meshes as the build writes them."""
    out = {}
    for name in NAMES:
        folder = tmp_path_factory.mktemp(name)
        path = _design_file(name, folder)
        laminate = build_laminate(load_design(path))
        chain = build_chain(laminate)
        meshes = link_meshes(laminate, chain)
        dynamics = robot_dynamics(laminate, chain)
        write_robot(laminate, folder, chain, meshes, dynamics)
        write_mjcf(laminate, folder, chain, meshes, dynamics)
        out[name] = (path, laminate, folder / "robot" / "robot.xml")
    return out



def _full_mass(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's joint-space inertia at ``data``'s configuration, column by column."""
    mass = np.zeros((model.nv, model.nv))
    column = np.zeros(model.nv)
    for i, unit in enumerate(np.eye(model.nv)):
        mujoco.mj_mulM(model, data, column, unit)
        mass[:, i] = column
    return mass


@pytest.mark.parametrize("name", NAMES)
def test_mjcf_is_the_simulated_chain(robots, name):
    """Same joints in the same order, the same mass matrix with the identified armature, the tip
    where Pinocchio puts it, gravity as mounted, a flat keyframe and the pumps' pressure range."""
    _, laminate, xml = robots[name]
    model = mujoco.MjModel.from_xml_path(str(xml))
    sim = chain_model(laminate, build_chain(laminate))
    chain = sim.chain
    assert [model.joint(i).name for i in range(model.njnt)] == list(chain.joint_names)
    assert [model.actuator(i).name for i in range(model.nu)] == [f"{j}_{s}" for j in chain.joint_names
                                                                 for s in ("top", "bottom")]
    data = mujoco.MjData(model)
    pdata = chain.model.createData()
    site = model.site(chain.end_effector_frame).id
    for q in np.random.default_rng(2).uniform(chain.lower_rad, chain.upper_rad, (5, chain.nq)):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        want = pin.crba(chain.model, pdata, q)
        want = np.triu(want) + np.triu(want, 1).T
        assert np.allclose(_full_mass(model, data), want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
        pin.framesForwardKinematics(chain.model, pdata, q)
        assert np.allclose(data.site_xpos[site], pdata.oMf[chain.frame_id(chain.end_effector_frame)].translation, atol=1e-12)
    gravity = laminate.design.hardware.gravity_direction if laminate.design.hardware else (0.0, 0.0, -1.0)
    assert np.allclose(model.opt.gravity, 9.80665 * np.asarray(gravity) / np.linalg.norm(gravity), rtol=1e-15)
    assert np.array_equal(model.key("flat").qpos, np.zeros(chain.nq))
    assert np.array_equal(model.jnt_range, np.column_stack([chain.lower_rad, chain.upper_rad]))
    assert np.allclose(model.actuator_ctrlrange, [[0.0, p] for p in np.repeat(sim.p_max_psi, 2)], rtol=1e-15)


def test_identified_inertia_is_the_joints_armature(robots):
    """single_joint.yaml's identified 1e-3 kg m^2 (Table 2's J_pm) is M_00 in MuJoCo, as in the
    simulator; the links keep the layers' 5e-7."""
    _, laminate, xml = robots["single_joint"]
    model = mujoco.MjModel.from_xml_path(str(xml))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert _full_mass(model, data)[0, 0] == pytest.approx(1e-3, rel=1e-12)
    layers = build_chain(laminate)
    assert pin.crba(layers.model, layers.data(), layers.neutral())[0, 0] < 1e-6 < model.dof_armature[0]


@pytest.mark.parametrize("name", NAMES)
def test_each_pouch_actuator_is_the_pouch_law(robots, name):
    """Every actuator alone, at several angles, rates and pressures, gives the torque of the
    chain simulator's pouch law (kinematics.plant.chain_dynamics) and of eqs (1)-(4)
    (kinematics.plant.pouch) to 1e-9; the hinge's passive torque is the simulator's too."""
    _, laminate, xml = robots[name]
    model = mujoco.MjModel.from_xml_path(str(xml))
    data = mujoco.MjData(model)
    act = chain_model(laminate, build_chain(laminate)).actuators
    n = model.nq
    rng = np.random.default_rng(4)
    zero = np.zeros(n)
    for _ in range(6):
        q = rng.uniform(act.theta_min_rad, act.theta_max_rad)
        v = rng.normal(0.0, 5.0, n)
        passive = act.torque(q, v, zero, zero)  # the hinge alone, inside the limits
        for a in range(model.nu):
            pressure = rng.uniform(0.0, model.actuator_ctrlrange[a, 1])
            p = np.zeros((2, n))
            p[a % 2, a // 2] = pressure
            data.qpos[:], data.qvel[:], data.ctrl[:] = q, v, 0.0
            data.ctrl[a] = pressure
            mujoco.mj_forward(model, data)
            want = (act.torque(q, v, p[0], p[1]) - passive)[a // 2]
            assert data.actuator_force[a] == pytest.approx(want, rel=1e-9, abs=1e-15)
            j = a // 2  # and the single joint's eqs (1)-(4), kinematics.plant.pouch
            joint = JointParams(act.c_k0_nm_per_rad_psi[j], act.c_k1_nm_per_rad_psi[j], act.c_b0_nms_per_rad_psi[j],
                                act.c_b1_nms_per_rad_psi[j], act.theta_min_rad[j], act.theta_max_rad[j])
            law = spring_torque(joint, q[j], p[0, j], p[1, j]) - equivalent_damping(joint, p[0, j], p[1, j]) * v[j]
            assert data.actuator_force[a] == pytest.approx(law, rel=1e-9, abs=1e-15)
        assert data.qfrc_passive == pytest.approx(passive, rel=1e-9, abs=1e-18)


@pytest.mark.parametrize("name", NAMES)
def test_limits_are_the_simulators_end_stops(robots, name):
    """One joint past a limit, moving: MuJoCo's limit force is the simulator's stop,
    -K r - B r', to 1e-3 (the soft constraint's impedance, 1e-4, and the inertia's change from
    the flat configuration, which the stop's scaling uses)."""
    _, laminate, xml = robots[name]
    model = mujoco.MjModel.from_xml_path(str(xml))
    data = mujoco.MjData(model)
    act = chain_model(laminate, build_chain(laminate)).actuators
    n = model.nq
    zero = np.zeros(n)
    for i in range(n):
        for side, limit in ((1.0, act.theta_max_rad[i]), (-1.0, act.theta_min_rad[i])):
            q, v = np.zeros(n), np.zeros(n)
            q[i], v[i] = limit + side * 0.02, side * 0.5  # 1.1 deg in, still going
            data.qpos[:], data.qvel[:], data.ctrl[:] = q, v, 0.0
            mujoco.mj_forward(model, data)
            inside = q.copy()
            inside[i] = limit
            stop = act.torque(q, v, zero, zero)[i] - act.torque(inside, v, zero, zero)[i]
            assert stop * side < 0
            assert data.qfrc_constraint[i] == pytest.approx(stop, rel=1e-3)


def test_urdf_joints_carry_the_hinge_damping(robots):
    _, _, xml = robots["manipulator_3dof"]
    model = pin.buildModelFromUrdf(str(xml.parent / "robot.urdf"))
    assert np.array_equal(model.damping, np.full(model.nv, PASSIVE_DAMPING_NMS_PER_RAD))


def test_build_writes_the_mjcf_and_lists_it(shipped_builds):
    """``laminate build`` writes robot/robot.xml beside the URDF, loadable from there with its
    meshes, deterministic, and in the manifest."""
    for name, folder in shipped_builds.items():
        xml = folder / "robot" / "robot.xml"
        model = mujoco.MjModel.from_xml_path(str(xml))
        assert model.nmesh == model.nbody - 1  # a mesh per link (the world has none)
        manifest = (folder / "manifest.json").read_text()
        assert "robot/robot.xml" in manifest, name
        laminate = build_laminate(load_design(DESIGNS / f"{name}.yaml"))
        chain = build_chain(laminate)
        again = write_mjcf(laminate, folder.parent / f"{name}_again", chain, link_meshes(laminate, chain),
                           robot_dynamics(laminate, chain))
        assert again.read_bytes() == xml.read_bytes()


@pytest.mark.parametrize(("flag", "value"), [("--plant-substeps", "0"), ("--plant-substeps", "101"),
                                             ("--trajectory-every", "0")])
def test_step_options_refuse_what_they_cannot_do(flag, value):
    result = runner.invoke(app, ["simulate", str(DESIGNS / "single_joint.yaml"), flag, value])
    assert result.exit_code == 2
    assert flag in result.output and "Traceback" not in result.output


# --- the simulator's runs replayed in MuJoCo ------------------------------------------------

DURATION_S = "2"
# design, simulate's arguments, how the run is replayed: "chain" (the chain simulator, gravity as
# the MJCF has it), "weightless" (--no-gravity, MuJoCo's gravity off too: a lying generated chain
# cannot hold itself up under the model-based controller) or "thesis joint" (the single-joint
# model of thesis ch. 2-5: no gravity, no hinge spring or damper, so MuJoCo's are taken off too,
# and pressures averaged over each period, as that simulator holds them).
STEP = ["--task", "step", "--step-angle", "10"]
RUNS = [
    ("single_joint", ["--controller", "open-loop", "--task", "step", "--voltage", "5,2"], "thesis joint"),
    ("single_joint", ["--controller", "model-based", "--task", "sine"], "chain"),
    ("manipulator_3dof", ["--controller", "open-loop", "--task", "via", "--via", "0,0,0", "--voltage", "5,2"], "chain"),
    ("manipulator_3dof", ["--controller", "model-based", "--task", "sine"], "chain"),
    # Open loop, the pumps take their channels' R_f C_f (0.3-0.8 s from the layout, docs/model.md
    # §8) to fill, so a chain lying flat first falls on near-empty pouches and its weight strikes
    # its first joint on its stop (gen11: -92.3 deg against -91.3 at 0.21 s; gen3: -93.5 against
    # -89.9 at 0.37 s). The stop is a barely damped spring (gen11's j1: 91 Hz, 0.057 of critical),
    # to which the simulator's first-order implicit step adds about h omega / 2 of critical
    # (docs/model.md §8): 0.29 at 1 ms, 0.029 at 0.1 ms, 0.003 at 10 us. That error is the
    # simulator's, so these runs take a 10 us step:
    # gen11 against MuJoCo (which its own half step moves by 0.001 deg) is 0.21 deg RMS at 1 ms,
    # 0.19 at 0.1 ms, 0.086 at 25 us, 0.040 at 10 us, and its 0.1 ms run is itself 0.15 deg off
    # the 10 us one; gen3 0.27 deg at 0.1 ms, 0.032 at 10 us.
    ("gen11", ["--controller", "open-loop", *STEP, "--voltage", "4,2", "--plant-substeps", "100"], "chain"),
    ("gen11", ["--controller", "model-based", *STEP], "weightless"),
    # gen3's six links are where the 1 ms plant step's own error shows: under the model-based
    # controller MuJoCo is 0.12 deg RMS off the 1 ms run and 0.012 off the 0.1 ms one (first order
    # in the step: the simulator's error)
    ("gen3", ["--controller", "model-based", *STEP, "--plant-substeps", "10"], "weightless"),
    ("gen3", ["--controller", "open-loop", *STEP, "--voltage", "4,2", "--plant-substeps", "100"], "chain"),
]


def _replay(model: mujoco.MjModel, pressures: np.ndarray, mean: bool) -> np.ndarray:
    """Joint angles (T x n, rad) of the MJCF from its flat keyframe, each 1 ms control period at the
    pressures the simulator held over it (rows of ``pressures``: the recorded ones, T x 2n)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("flat").id)
    steps = round(1e-3 / model.opt.timestep)
    assert steps * model.opt.timestep == pytest.approx(1e-3, rel=1e-12)
    q = np.empty((len(pressures), model.nq))
    q[0] = data.qpos
    for k in range(len(pressures) - 1):
        data.ctrl[:] = 0.5 * (pressures[k] + pressures[k + 1]) if mean else pressures[k + 1]
        for _ in range(steps):
            mujoco.mj_step(model, data)
        q[k + 1] = data.qpos
    return q


@pytest.mark.parametrize(("name", "args", "replay"), RUNS, ids=[f"{r[0]}-{r[1][1]}-{r[2]}" for r in RUNS])
def test_mjcf_follows_the_simulated_run(robots, tmp_path, name, args, replay):
    """Driven with the pressures ``simulate --trajectory-every 1`` recorded every 1 ms, the MJCF's
    joints follow the simulator's within 0.1 deg RMS (each joint), open loop and under the
    model-based controller."""
    path, _, xml = robots[name]
    model = mujoco.MjModel.from_xml_path(str(xml))
    gravity = ["--gravity-dir", ",".join(repr(float(g)) for g in model.opt.gravity)]
    if replay != "chain":
        model.opt.gravity[:] = 0.0
        gravity = ["--no-gravity"] if replay == "weightless" else []
    if replay == "thesis joint":
        model.jnt_stiffness[:] = 0.0
        model.dof_damping[:] = 0.0
    result = runner.invoke(app, ["simulate", str(path), *args, *gravity, "--duration", DURATION_S,
                                 "--trajectory-every", "1", "--json", "-o", str(tmp_path / "sim")])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["trajectory_csv"]["row_period_s"] == 1e-3
    with (tmp_path / "sim" / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    joints = [model.joint(i).name for i in range(model.njnt)]
    q_sim = np.array([[float(r[f"{j}_q_rad"]) for j in joints] for r in rows])
    pressures = np.array([[float(r[f"{j}_p_{s}_psi"]) for j in joints for s in ("top", "bottom")] for r in rows])
    # the pumps hold at most ctrlrange, but a pump driven at 12 V overshoots it for a moment (gen3
    # under the model-based controller: 2.52 psi against 2.4): a replay takes what was recorded
    model.actuator_ctrllimited[:] = 0
    assert np.ptp(q_sim, axis=0).max() > np.radians(5.0)  # the run moves
    rms_deg = np.degrees(np.sqrt(np.mean((_replay(model, pressures, replay == "thesis joint") - q_sim) ** 2, axis=0)))
    print(name, args[1], "RMS deg per joint", np.round(rms_deg, 4))
    assert rms_deg.max() < 0.1, rms_deg
