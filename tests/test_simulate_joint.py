"""The single-joint simulator: exactness against solve_ivp, robustness, determinism, and the
reproduction's qualitative results (Table 3 trend, step without steady-state error)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from kinematics.control.controllers import HierarchicalController, OpenLoopController
from kinematics.control.reference import sine_reference, step_reference
from kinematics.plant.pouch import TABLE2_JOINT, JointParams, joint_acceleration, joint_step_exact
from kinematics.plant.pump import TABLE2_PUMP, continuous_matrices
from kinematics.sim.joint import SimConfig, simulate_joint
from kinematics.sim.joint_tasks import JointTask, Plant, run_joint_task

A, B = continuous_matrices(TABLE2_PUMP)


def rhs(joint: JointParams, v0: float, v1: float):
    def f(_t: float, x: np.ndarray) -> np.ndarray:
        d = np.empty(8)
        d[0:3] = A @ x[0:3] + B * v0
        d[3:6] = A @ x[3:6] + B * v1
        d[6] = x[7]
        d[7] = joint_acceleration(joint, x[6], x[7], max(x[2], 0.0), max(x[5], 0.0))
        return d

    return f


@pytest.mark.parametrize("p0,p1,b", [(1.0, 1.0, 2e-4), (0.2, 1.5, 0.5), (0.5, 0.5, 0.0632), (0.0, 0.0, 0.0), (0.0, 0.0, 1e-3)])
def test_exact_joint_step_matches_solve_ivp(p0, p1, b):
    j = TABLE2_JOINT
    k0, k1 = 0.5 * p0, 0.5 * p1
    h = 0.05

    def f(_t, x):
        return [x[1], (-k0 * (x[0] - j.theta_max_rad) - k1 * (x[0] - j.theta_min_rad) - b * x[1] + 0.01) / j.inertia_kg_m2]

    ref = solve_ivp(f, (0, h), [0.3, -2.0], rtol=1e-12, atol=1e-14).y[:, -1]
    got = joint_step_exact(0.3, -2.0, k0, k1, b, j, h, torque_nm=0.01)
    assert got == pytest.approx(tuple(ref), rel=1e-8, abs=1e-10)


def test_open_loop_run_agrees_with_solve_ivp():
    t_end = 1.5
    ref = step_reference(t_end, 0.0, 0.0)
    errs = []
    for sub in (1, 10):
        run = simulate_joint(OpenLoopController(6.0, 3.0), ref, config=SimConfig(plant_substeps=sub))
        sol = solve_ivp(rhs(TABLE2_JOINT, 6.0, 3.0), (0, t_end), np.zeros(8), method="Radau", t_eval=run.t_s,
                        rtol=1e-10, atol=1e-12)
        assert run.pressure_psi[:, 0] == pytest.approx(sol.y[2], abs=1e-9)  # exact ZOH
        assert run.pressure_psi[:, 1] == pytest.approx(sol.y[5], abs=1e-9)
        errs.append(np.max(np.abs(run.theta_rad - sol.y[6])))
    assert errs[0] < 1e-3
    assert errs[1] < errs[0] / 5  # second order in the pressure variation over a step


def test_closed_loop_run_agrees_with_solve_ivp():
    t_end, dt = 0.4, 1e-3
    ref = step_reference(t_end, math.pi / 3, 1.0)
    run = simulate_joint(HierarchicalController(TABLE2_JOINT), ref)
    ctl = HierarchicalController(TABLE2_JOINT)
    x = np.zeros(8)
    theta = [0.0]
    for k in range(ref.t_s.size - 1):
        v0, v1 = ctl.step(k * dt, math.pi / 3, 1.0, x[6], max(x[2], 0.0), max(x[5], 0.0))
        x = solve_ivp(rhs(TABLE2_JOINT, v0, v1), (k * dt, (k + 1) * dt), x, method="Radau", rtol=1e-9, atol=1e-11).y[:, -1]
        x[2], x[5] = max(x[2], 0.0), max(x[5], 0.0)
        theta.append(x[6])
    assert np.max(np.abs(run.theta_rad - np.array(theta))) < 2e-3
    assert run.theta_rad[-1] == pytest.approx(theta[-1], abs=5e-4)


def test_no_nan_or_runaway_under_saturation_and_at_zero_pressure():
    ref = step_reference(3.0, 0.0, 0.0)
    zero = simulate_joint(OpenLoopController(0.0, 0.0), ref)  # nothing inflates
    assert np.all(zero.pressure_psi == 0.0) and np.all(zero.theta_rad == 0.0)
    for name in ("theta_det_rad", "theta_filter_rad", "k_eq_nm_per_rad"):
        assert np.all(np.isfinite(getattr(zero, name)))
    full = simulate_joint(OpenLoopController(12.0, 12.0), ref)
    assert np.all(np.isfinite(full.theta_rad)) and full.pressure_psi.max() < 6.0
    # a stiffness the pumps cannot reach: the top pump pinned at 12 V, the state finite and
    # bounded, the angle roughly kept (demands scale down together), the stiffness given up
    ref = step_reference(3.0, 1.2, 20.0)
    run = simulate_joint(HierarchicalController(TABLE2_JOINT), ref, config=SimConfig(feedback="filter", seed=3))
    assert np.all(np.isfinite(run.theta_rad)) and np.max(np.abs(run.theta_rad)) < math.pi
    assert np.all((run.voltage_v >= 0.0) & (run.voltage_v <= 12.0))
    assert run.voltage_v[:, 0].max() == 12.0
    assert run.pressure_psi[-1, 0] == pytest.approx(2.4, abs=0.01)  # what 12 V holds
    assert 0.8 < run.theta_rad[-1] < 1.3
    assert run.k_eq_nm_per_rad[-1] < 2.0


def test_same_seed_same_run():
    ref = sine_reference(1.0, 1.0, 0.4)
    runs = [simulate_joint(HierarchicalController(TABLE2_JOINT), ref, config=SimConfig(feedback="filter", seed=s))
            for s in (5, 5, 6)]
    assert np.array_equal(runs[0].theta_rad, runs[1].theta_rad)
    assert np.array_equal(runs[0].sensor_v, runs[1].sensor_v)
    assert not np.array_equal(runs[0].sensor_v, runs[2].sensor_v)


def test_mismatched_periods_are_refused():
    with pytest.raises(ValueError):
        simulate_joint(OpenLoopController(1, 1, dt_s=2e-3), step_reference(0.1, 0.0, 0.0))


def test_step_settles_without_steady_state_error():
    res = run_joint_task(Plant(), JointTask(controller="hierarchical", task="step", duration_s=4.0))
    m = res.metrics
    assert abs(m["steady_state_error_rad"]) < 1e-3
    assert m["settling_time_s"] < 1.0
    assert m["final_stiffness_nm_per_rad"] == pytest.approx(1.0, abs=5e-3)
    assert np.max(res.run.theta_rad) < math.pi / 3 + 0.1  # little overshoot
    assert np.max(np.abs(res.run.theta_rad[-500:] - math.pi / 3)) < 2e-3  # settled, not ringing


def test_table3_trend_error_grows_with_frequency():
    errs = []
    for f in (0.5, 1.0, 2.0):
        res = run_joint_task(Plant(), JointTask(controller="hierarchical", task="sine", freq_hz=f, duration_s=1.5 + 2 / f))
        errs.append(res.metrics["rms_angle_error_rad"])
    assert errs == sorted(errs)
    assert errs[-1] > 2 * errs[0]


# --- end stops at the joint limits ------------------------------------------------------------


@pytest.mark.parametrize("theta, omega, p0, p1", [(TABLE2_JOINT.theta_max_rad + 0.05, 1.0, 2.0, 0.5),
                                                  (TABLE2_JOINT.theta_min_rad - 0.02, -3.0, 0.0, 0.0)])
def test_exact_joint_step_inside_the_end_stop_matches_solve_ivp(theta, omega, p0, p1):
    j = TABLE2_JOINT
    h = 2e-3  # short enough that the link stays beyond the limit over the step

    def f(_t, x):
        return [x[1], joint_acceleration(j, x[0], x[1], p0, p1)]

    sol = solve_ivp(f, (0, h), [theta, omega], rtol=1e-12, atol=1e-14)
    assert np.all((sol.y[0] > j.theta_max_rad) | (sol.y[0] < j.theta_min_rad))
    got = joint_step_exact(theta, omega, 0.5 * p0, 0.5 * p1, 1e-4 * (p0 + p1), j, h)
    assert got == pytest.approx(tuple(sol.y[:, -1]), rel=1e-8, abs=1e-10)


def test_link_driven_onto_its_limit_is_stopped_there_and_agrees_with_solve_ivp():
    # top pump full, bottom empty: the equilibrium (1) is theta_max itself, and the barely damped
    # link swings about it; without a stop it would reach ~pi
    t_end = 1.5
    ref = step_reference(t_end, 0.0, 0.0)
    errs = []
    for sub in (1, 10):
        run = simulate_joint(OpenLoopController(12.0, 0.0), ref, config=SimConfig(plant_substeps=sub))
        sol = solve_ivp(rhs(TABLE2_JOINT, 12.0, 0.0), (0, t_end), np.zeros(8), method="Radau", t_eval=run.t_s,
                        rtol=1e-10, atol=1e-12)
        assert np.sum(run.theta_rad > TABLE2_JOINT.theta_max_rad) > 50  # it does sit in the stop
        assert run.theta_rad.max() < TABLE2_JOINT.theta_max_rad + 0.15
        errs.append(np.max(np.abs(run.theta_rad - sol.y[6])))
        assert sol.y[6].max() < TABLE2_JOINT.theta_max_rad + 0.15
    assert errs[0] < 0.1
    assert errs[1] < errs[0] / 10  # the stop's contact timing converges with the sub-step


def test_chapter4_angle_control_stays_within_the_joint_limits():
    # the 0.5 Hz chapter 4 run once swung to 150 deg on a +-90 deg joint
    task = JointTask(controller="angle", task="sine", freq_hz=0.5, duration_s=4.0, pressure_noise_std_psi=0.005)
    run = run_joint_task(Plant(), task).run
    assert np.all(np.isfinite(run.theta_rad))
    assert np.max(np.abs(run.theta_rad)) < TABLE2_JOINT.theta_max_rad + math.radians(10)
