"""Issue 7: the whole chain driven by its pouch motors.

Bounds stated here (and in the README), on Table 2's channel (the layout's: tests/test_pneumatics.py):
tip tracking of the shipped 3-DOF design on a 0.25 Hz tip circle within 1 mm RMS with gravity off
and on (the model-based controller); a run at a 10x
finer plant step agrees within 0.5 mm at the tip; energy drift of the unforced, undamped chain
under 1 % of its kinetic-energy swing over 0.2 s at 0.1 ms (0.26 % measured), first order in the step.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from design_examples import chain_design
from kinematics.control.bank import CHAIN_HIERARCHICAL_GAINS, make_controller_bank
from kinematics.control.controllers import HierarchicalController, pressure_pid_gains_for
from kinematics.control.estimation import bayes_estimate, estimator_params_for
from kinematics.plant.chain_dynamics import ChainActuators, ChainPlant, gravity_vector
from kinematics.plant.pouch import JointParams, equilibrium_angle
from kinematics.plant.pump import TABLE2_PUMP, discretize
from kinematics.plant.pump import step as pump_step
from kinematics.plant.sensors import DEFAULT_SENSORS, SensorState, measure
from kinematics.robot.chain import build_chain
from kinematics.sim.actuation import advance_pumps, chain_hardware, sense
from kinematics.sim.chain import ChainSimConfig, simulate_chain
from kinematics.sim.chain_tasks import circle_task, points_task, sine_task, step_task, via_task
from kinematics.sim.design_plant import chain_model, thesis_channels
from kinematics.sim.errors import TaskError
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


@pytest.fixture(scope="module")
def arm():
    laminate = build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml"))
    chain = build_chain(laminate)
    return chain, thesis_channels(chain_model(laminate, chain))


def _no_passive(model, **changes):
    z = np.zeros(model.chain.nq)
    actuators = dataclasses.replace(model.actuators, passive_k_nm_per_rad=z, passive_b_nms_per_rad=z, **changes)
    return dataclasses.replace(model, actuators=actuators)


def test_zero_pressure_without_gravity_stays_at_rest(arm):
    chain, model = arm
    traj = step_task(chain, 1.0, 1e-3, np.zeros(chain.nq), np.full(chain.nq, 1e-3))
    run = simulate_chain(model, traj, ChainSimConfig(controller="open-loop", voltages_v=(0.0, 0.0), gravity=False))
    assert np.all(run.pressure_psi == 0.0)
    assert np.all(run.q_rad == 0.0) and np.all(run.v_rad_s == 0.0)


def test_gravity_sags_the_chain_and_it_comes_to_rest(arm):
    chain, model = arm
    traj = step_task(chain, 8.0, 1e-3, np.zeros(chain.nq), np.full(chain.nq, 1e-3))
    flat = simulate_chain(model, traj, ChainSimConfig(controller="open-loop", voltages_v=(6.0, 6.0), gravity=False))
    sag = simulate_chain(model, traj, ChainSimConfig(controller="open-loop", voltages_v=(6.0, 6.0), gravity=True))
    difference = sag.q_rad[-1] - flat.q_rad[-1]
    assert np.max(np.abs(difference)) > 0.05  # it sagged
    # at rest the pouch springs supply the holding torque g(q) = -k (q - theta_eq): the sag
    # points against it
    plant = ChainPlant(chain, model.actuators, gravity_vector(True))
    assert float(difference @ plant.gravity_torque(sag.q_rad[-1])) < 0
    assert np.max(np.abs(sag.v_rad_s[-200:])) < 1e-3  # and it came to rest


def test_steady_state_under_constant_pressure_is_equation_1(arm):
    chain, model = arm
    model = _no_passive(model)
    traj = step_task(chain, 10.0, 1e-3, np.zeros(chain.nq), np.full(chain.nq, 1e-3))
    run = simulate_chain(model, traj, ChainSimConfig(controller="open-loop", voltages_v=(9.0, 3.0), gravity=False))
    a = model.actuators
    for i in range(chain.nq):
        params = JointParams(a.c_k0_nm_per_rad_psi[i], a.c_k1_nm_per_rad_psi[i], a.c_b0_nms_per_rad_psi[i],
                             a.c_b1_nms_per_rad_psi[i], a.theta_min_rad[i], a.theta_max_rad[i], 1e-3)
        expected = equilibrium_angle(params, run.pressure_psi[-1, 0, i], run.pressure_psi[-1, 1, i])
        assert expected > 0.1  # top pump harder: bends toward the top face
        assert run.q_rad[-1, i] == pytest.approx(expected, abs=1e-4)


def _energy_drift(chain, model, dt):
    z = np.zeros(chain.nq)
    free = dataclasses.replace(
        model.actuators, c_k0_nm_per_rad_psi=z, c_k1_nm_per_rad_psi=z, c_b0_nms_per_rad_psi=z, c_b1_nms_per_rad_psi=z,
        passive_k_nm_per_rad=z, passive_b_nms_per_rad=z, theta_min_rad=z - 10, theta_max_rad=z + 10,
    )
    plant = ChainPlant(chain, free, gravity_vector(True))
    q, v = np.array([0.3, -0.2, 0.4]), np.zeros(chain.nq)
    e0 = plant.energy_j(q, v)
    energies, kinetic = [], []
    for _ in range(round(0.2 / dt)):
        q, v = plant.step(q, v, z, z, dt)
        energies.append(plant.energy_j(q, v))
        kinetic.append(plant.energy_j(q, v) - plant.energy_j(q, np.zeros_like(v)))
    return np.max(np.abs(np.array(energies) - e0)) / np.max(kinetic)


def test_energy_of_the_free_chain_is_conserved_to_first_order(arm):
    chain, model = arm
    coarse = _energy_drift(chain, model, 1e-4)
    fine = _energy_drift(chain, model, 1e-5)
    assert coarse < 0.01
    assert fine < coarse / 5  # first order in the step


def test_tip_circle_tracks_within_bounds_and_agrees_with_a_finer_step(arm):
    chain, model = arm
    k = model.default_stiffness()
    traj = circle_task(chain, 4.0, 1e-3, None, 0.25, k)
    off = simulate_chain(model, traj, ChainSimConfig(gravity=False))
    assert off.metrics()["rms_tip_error_mm"] < 1.0
    on = simulate_chain(model, traj, ChainSimConfig())
    fine = simulate_chain(model, traj, ChainSimConfig(plant_substeps=10))
    assert on.metrics()["rms_tip_error_mm"] < 1.0
    assert np.max(np.linalg.norm(on.tip_m - fine.tip_m, axis=1)) < 0.5e-3
    plain = simulate_chain(model, traj, ChainSimConfig(controller="hierarchical"))
    assert plain.metrics()["rms_tip_error_mm"] > on.metrics()["rms_tip_error_mm"]  # the thesis's law does worse
    for run in (off, on, fine, plain):
        assert run.voltage_v.min() >= 0.0 and run.voltage_v.max() <= 12.0
        assert np.all(np.isfinite(run.q_rad))


def test_same_seed_same_run_and_different_seed_differs(arm):
    chain, model = arm
    traj = sine_task(chain, 0.5, 1e-3, np.full(chain.nq, 0.2), 1.0, model.default_stiffness())
    a = simulate_chain(model, traj, ChainSimConfig(seed=3))
    b = simulate_chain(model, traj, ChainSimConfig(seed=3))
    c = simulate_chain(model, traj, ChainSimConfig(seed=4))
    assert np.array_equal(a.q_rad, b.q_rad)
    assert not np.array_equal(a.q_hat_rad, c.q_hat_rad)


def test_tasks_reject_what_the_chain_cannot_do(arm):
    chain, model = arm
    k = model.default_stiffness()
    with pytest.raises(TaskError, match="out of reach"):
        points_task(chain, 2.0, 1e-3, np.array([[1.0, 1.0, 1.0]]), k)
    with pytest.raises(TaskError, match="outside its limits"):
        via_task(chain, 2.0, 1e-3, np.array([[3.0, 0.0, 0.0]]), k)
    via = via_task(chain, 2.0, 1e-3, np.array([[0.3, 0.2, -0.1], [0.0, 0.4, 0.2]]), k)
    assert np.allclose(via.q_rad[-1], [0.0, 0.4, 0.2]) and np.allclose(via.q_rad[0], 0.0)


def test_generated_20_joint_chain_runs(tmp_path):
    laminate = build_laminate(chain_design(20))
    chain = build_chain(laminate)
    model = chain_model(laminate, chain)
    traj = sine_task(chain, 0.3, 1e-3, np.full(chain.nq, 0.1), 1.0, model.default_stiffness())
    run = simulate_chain(model, traj, ChainSimConfig())
    assert run.q_rad.shape == (traj.t_s.size, 20) and np.all(np.isfinite(run.q_rad))


@pytest.mark.parametrize("theta_des, k_des", [(0.5, 1.0), (0.5, 3.0), (1.3, 1.0)])
def test_bank_of_one_runs_the_single_joint_law(theta_des, k_des):
    """The controller bank's hierarchical joint is the single-joint chapter 5 controller (one
    kernel), its Algorithm 1 is the single-joint estimate wherever that is sane, and the chain's
    simulated sensors and pumps are the single-joint ones, step by step, also where the demands
    saturate (k_des 3 asks more than 2.4 psi can give; 1.3 rad sits near the limit)."""
    joint = JointParams()
    low = pressure_pid_gains_for(TABLE2_PUMP)
    scalar = HierarchicalController(joint, gains=CHAIN_HIERARCHICAL_GAINS, low_level=(low, low), dt_s=1e-3)
    pump = discretize(TABLE2_PUMP, 1e-3)
    one = lambda x: np.array([x], dtype=float)  # noqa: E731
    actuators = ChainActuators(one(joint.c_k0_nm_per_rad_psi), one(joint.c_k1_nm_per_rad_psi),
                               one(joint.c_b0_nms_per_rad_psi), one(joint.c_b1_nms_per_rad_psi),
                               one(joint.theta_min_rad), one(joint.theta_max_rad), one(0.0), one(0.0))
    estimator = estimator_params_for(DEFAULT_SENSORS)
    bank = make_controller_bank(("j",), actuators, one(joint.inertia_kg_m2), [estimator], [(TABLE2_PUMP, TABLE2_PUMP)],
                                one(k_des), controller="hierarchical", estimator="bayes")
    hardware = chain_hardware([DEFAULT_SENSORS], [(TABLE2_PUMP, TABLE2_PUMP)], 1e-3)
    play_state, pumps, volts_sensed = np.zeros((2, 1)), np.zeros((3, 2)), np.zeros((2, 1))
    scalar_pumps = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
    rng = np.random.default_rng(0)
    sensor_state = SensorState()
    clipped_steps = same_estimate = 0
    for k in range(400):
        theta = 0.8 * np.sin(0.02 * k)
        p0, p1 = scalar_pumps[0][2], scalar_pumps[1][2]
        noise = rng.normal(0, 0.03, 2)
        sensor_state, vs0, vs1 = measure(DEFAULT_SENSORS, sensor_state, theta, (noise[0], noise[1]))
        sense(hardware.sensors, play_state, one(theta), noise[:, None], volts_sensed)
        assert volts_sensed[:, 0] == pytest.approx([vs0, vs1], abs=1e-12)
        volts = bank.step(volts_sensed, pumps[2].reshape(2, 1), one(theta_des), one(k_des), one(0.0))
        est = float(bank.theta_hat_rad[0])
        assert joint.theta_min_rad <= est <= joint.theta_max_rad
        same_estimate += est == pytest.approx(bayes_estimate(estimator, joint, p0, p1, vs0, vs1), abs=1e-12)
        v0, v1 = scalar.step(0.0, theta_des, k_des, est, p0, p1)
        assert volts[:, 0] == pytest.approx([v0, v1], abs=1e-9)
        assert bank.pressure_demand_psi[:, 0] == pytest.approx(scalar.pressure_demand_psi, abs=1e-12)
        scalar_pumps = [pump_step(pump, *scalar_pumps[0][:3], v0), pump_step(pump, *scalar_pumps[1][:3], v1)]
        advance_pumps(hardware.ad, hardware.bd, pumps, volts)
        assert pumps[:, 0] == pytest.approx(scalar_pumps[0], rel=1e-9, abs=1e-12)
        assert pumps[:, 1] == pytest.approx(scalar_pumps[1], rel=1e-9, abs=1e-12)
        clipped_steps += scalar.demand_clipped
    assert same_estimate > 390  # all but the first readings, before the pouches hold any pressure
    assert pumps[2].min() > 0.1  # the loop did pressurise both pouches
    if k_des > 2.0:
        assert clipped_steps > 50  # the stiff case does run into the pressure limit


def test_default_circle_fits_an_oblique_chain_and_a_single_joint_refuses_one():
    from design_examples import chain_data
    from laminate.design.spec import design_from_data

    data = chain_data(3)
    links = data["linkage"]["chain"]["links"]
    links[0]["heading_deg"], links[1]["heading_deg"] = -25.0, 40.0
    links[1]["joint"]["axis_deg"], links[2]["joint"]["axis_deg"] = 70.0, 110.0
    for link in links:
        link["length_mm"] = 40.0
    laminate = build_laminate(design_from_data(data))
    chain = build_chain(laminate)
    model = chain_model(laminate, chain)
    traj = circle_task(chain, 2.0, 1e-3, None, 0.25, model.default_stiffness())
    assert traj.tip_m is not None and np.all(np.isfinite(traj.q_rad))
    single = build_laminate(load_design(DESIGNS / "single_joint.yaml"))
    one = build_chain(single)
    with pytest.raises(TaskError, match="only one direction"):
        circle_task(one, 2.0, 1e-3, None, 0.25, np.ones(1))
    with pytest.raises(TaskError, match="leaves the workspace") as err:
        circle_task(chain, 2.0, 1e-3, 1.0, 0.25, model.default_stiffness())
    assert err.value.parameter == "radius_mm" and "--" not in str(err.value)


def test_the_simulator_advances_the_links_by_chain_plant_step(arm):
    """What the pin.aba and energy tests check is the simulator's own step: replaying a run's
    pouch pressures through ChainPlant.step gives its joint angles to the bit."""
    chain, model = arm
    traj = sine_task(chain, 0.3, 1e-3, np.full(chain.nq, 0.3), 1.0, model.default_stiffness())
    for gravity in (True, False):
        run = simulate_chain(model, traj, ChainSimConfig(gravity=gravity))
        plant = ChainPlant(chain, model.actuators, gravity_vector(gravity))
        q, v = run.q_rad[0], run.v_rad_s[0]
        for k in range(traj.t_s.size - 1):  # the pressures at the end of each period drive it
            q, v = plant.step(q, v, run.pressure_psi[k + 1, 0], run.pressure_psi[k + 1, 1], 1e-3)
            assert np.array_equal(q, run.q_rad[k + 1]) and np.array_equal(v, run.v_rad_s[k + 1])
        assert np.max(np.abs(run.q_rad)) > 0.05  # the links did move


def test_implicit_step_has_the_articulated_body_acceleration_for_small_steps(arm):
    """(v+ - v) / dt of the simulator's step (ChainPlant.step) tends to pin.aba with the pouch
    torques applied explicitly, including damping (which aba itself would ignore)."""
    chain, model = arm
    plant = ChainPlant(chain, model.actuators, gravity_vector(True))
    q, v = np.array([0.3, -0.4, 0.5]), np.array([1.0, -2.0, 0.5])
    p0, p1 = np.array([1.5, 0.2, 2.0]), np.array([0.3, 1.8, 0.1])
    expected = plant.acceleration(q, v, p0, p1)
    assert np.linalg.norm(expected) > 1.0
    for dt in (1e-6, 1e-7):
        _, v_next = plant.step(q, v, p0, p1, dt)
        assert (v_next - v) / dt == pytest.approx(expected, rel=2e-3, abs=1e-3)
    z = np.zeros(3)
    undamped = ChainPlant(chain, dataclasses.replace(model.actuators, c_b0_nms_per_rad_psi=z, c_b1_nms_per_rad_psi=z,
                                                     passive_b_nms_per_rad=z), gravity_vector(True))
    # the pouch damping slows the joints (it acts through the explicit torque)
    assert float(v @ (expected - undamped.acceleration(q, v, p0, p1))) < 0


def test_short_tip_tasks_keep_the_whole_lead_in(arm):
    chain, model = arm
    traj = circle_task(chain, 0.5, 1e-3, None, 0.25, model.default_stiffness())
    assert traj.settle_s == pytest.approx(2.0)
    assert np.max(np.abs(np.diff(traj.q_rad, axis=0))) < 5e-3  # no jump into the path, rad per ms
