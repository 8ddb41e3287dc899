"""Controllers: chapter 4 (14)+(16)+(17), chapter 5 (22)-(26) with low-level PIDs, and the
beyond-thesis preview controller with the voltage-limited floor."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from kinematics.control.controllers import (
    AngleController,
    AngleGains,
    HierarchicalController,
    HierarchicalGains,
    OpenLoopController,
    PressurePID,
    PressurePIDGains,
    model_pump_map,
)
from kinematics.control.preview import (
    PreviewInverseController,
    inverse_feedforward,
    transition_weight,
)
from kinematics.control.reference import sine_reference
from kinematics.plant.pouch import TABLE2_JOINT, THESIS_A_P_PSI_PER_V, JointParams, equilibrium_angle, equivalent_stiffness
from kinematics.plant.pump import TABLE2_PUMP
from kinematics.sim.floor import voltage_limited_floor
from kinematics.sim.joint import SimConfig, initial_state_for_reference, run_metrics, simulate_joint
from kinematics.sim.joint_tasks import JointTask, Plant, run_joint_task

SKEWED = JointParams(c_k0_nm_per_rad_psi=0.3, c_k1_nm_per_rad_psi=0.8, theta_min_rad=-1.2, theta_max_rad=0.7)
ZERO_FB = HierarchicalGains(kp_theta_psi_per_rad=0, kp_k_psi_rad_per_nm=0, ki_theta_psi_per_rad_s=0,
                            ki_k_psi_rad_per_nm_s=0, kd_theta_psi_s_per_rad=0, kd_k_psi_s_rad_per_nm=0)


@pytest.mark.parametrize("joint", [TABLE2_JOINT, SKEWED])
def test_hierarchical_feedforward_steady_state_is_exact(joint):
    ctl = HierarchicalController(joint)
    for th in np.linspace(joint.theta_min_rad + 0.1, joint.theta_max_rad - 0.1, 7):
        for k in (0.5, 1.0, 1.5):
            p0, p1 = ctl.feedforward(th, k)
            assert equilibrium_angle(joint, p0, p1) == pytest.approx(th, abs=1e-12)
            assert equivalent_stiffness(joint, p0, p1) == pytest.approx(k, rel=1e-12)


def test_gain_matrices_have_the_form_25():
    g = HierarchicalGains(kp_theta_psi_per_rad=0.4, kp_k_psi_rad_per_nm=0.3, ki_theta_psi_per_rad_s=0,
                          ki_k_psi_rad_per_nm_s=0, kd_theta_psi_s_per_rad=0, kd_k_psi_s_rad_per_nm=0)
    th, k = 0.2, 1.0
    p_ff = HierarchicalController(TABLE2_JOINT, g).feedforward(th, k)
    pk = (p_ff[0], p_ff[1])  # measured pressures giving k_eff = k exactly
    # angle error only: P0 up, P1 down by k_theta e
    c = HierarchicalController(TABLE2_JOINT, g)
    p0, p1 = c.high_level(th, k, th - 0.1, *pk)
    assert (p0 - p_ff[0], p1 - p_ff[1]) == pytest.approx((0.04, -0.04))
    # stiffness error only: both up by k_k e
    c = HierarchicalController(TABLE2_JOINT, g)
    p0, p1 = c.high_level(th, k, th, pk[0] - 0.2, pk[1] - 0.2)  # k_eff = k - 0.2
    assert (p0 - p_ff[0], p1 - p_ff[1]) == pytest.approx((0.06, 0.06))


def test_angle_controller_is_14_16_17():
    a_p = np.array(THESIS_A_P_PSI_PER_V)
    g = AngleGains(p1_star_psi=0.8, kp_psi_per_rad=0.5)
    ctl = AngleController(TABLE2_JOINT, a_p, g)
    th = 0.3
    v = ctl.step(0.0, th, 1.0, th, 0.0, 0.0)  # no error: pure feedforward
    p0 = ctl.pressure_demand_psi[0]
    assert equilibrium_angle(TABLE2_JOINT, p0, 0.8) == pytest.approx(th)
    expected = np.clip(np.linalg.solve(a_p, [p0, 0.8]), 0, 12)
    assert v == pytest.approx(tuple(expected))
    ctl.step(0.0, th, 1.0, th - 0.2, 0.0, 0.0)
    assert ctl.pressure_demand_psi[0] == pytest.approx(p0 + 0.5 * 0.2)
    assert ctl.pressure_demand_psi[1] == 0.8
    # far off: voltages stay in the supply range
    v = ctl.step(0.0, 1.5, 1.0, -1.5, 0.0, 0.0)
    assert all(0.0 <= x <= 12.0 for x in v)


def test_model_pump_map_is_the_plant_dc_gain():
    assert model_pump_map((TABLE2_PUMP, TABLE2_PUMP)) == pytest.approx(np.diag([0.2, 0.2]))


def test_open_loop_saturates():
    assert OpenLoopController(15.0, -1.0).step(0, 0, 0, 0, 0, 0) == (12.0, 0.0)


def test_pressure_pid_anti_windup():
    g = PressurePIDGains(kp_v_per_psi=10.0, ki_v_per_psi_s=100.0, ff_v_per_psi=5.0)
    pid = PressurePID(g, 1e-3)
    v = math.nan
    for _ in range(5000):  # a demand the pump cannot meet: output pinned at 12 V
        v = pid.step(10.0, 0.5)
    assert v == 12.0
    assert pid.integral_v < 1.0  # did not wind up while saturated
    # demand drops below the measurement: the output leaves saturation at once
    assert pid.step(0.4, 0.5) < 12.0
    # without saturation the integrator removes a steady error: P-only would leave one
    pid = PressurePID(PressurePIDGains(kp_v_per_psi=2.0, ki_v_per_psi_s=20.0, ff_v_per_psi=0.0), 1e-3)
    for _ in range(100):
        v = pid.step(1.0, 0.9)
    assert v > 2.0 * 0.1 + 0.1


def _sine(f: float, settle: float = 1.5, periods: int = 2) -> tuple:
    ref = sine_reference(settle + periods / f, f, math.pi / 6)
    cfg = SimConfig(**initial_state_for_reference(TABLE2_JOINT, 0.0, 1.0))
    return ref, cfg, settle


def test_inverse_feedforward_alone_tracks_the_model():
    ref, cfg, settle = _sine(2.0)
    ff = inverse_feedforward(ref)
    # the planned pressures hold the planned equilibrium, which is not the reference at 2 Hz
    assert equilibrium_angle(TABLE2_JOINT, *ff.pressure_psi[300]) == pytest.approx(ff.theta_eq_rad[300], abs=1e-9)
    assert np.max(np.abs(ff.theta_eq_rad - ref.theta_rad)) > 0.05  # inertia matters at 2 Hz
    # the plan starts where the plant is (at rest at 0 rad, 1 N m/rad): feedforward alone is exact
    run = simulate_joint(PreviewInverseController(ref, gains=ZERO_FB, start=(0.0, 1.0)), ref, config=cfg)
    assert run_metrics(run, settle).rms_angle_error_rad < 2e-3
    # planned as if the plant were already moving: the start kicks the undamped link
    run = simulate_joint(PreviewInverseController(ref, gains=ZERO_FB), ref, config=cfg)
    assert run_metrics(run, settle).rms_angle_error_rad > 0.01


def test_transition_weight_is_smooth():
    t = np.array([0.0, 1e-4, 0.03, 1.0])
    w = transition_weight(t, 0.03)
    assert w[0] == 1.0 and 1.0 - w[1] < 1e-10 and 0 < w[2] < 1 and w[3] < 1e-9


@pytest.mark.parametrize("freq", [1.0, 2.0])
def test_preview_controller_beats_chapter_5_within_the_voltage_limits(freq):
    plant = Plant()
    common: dict[str, Any] = dict(task="sine", freq_hz=freq, duration_s=1.5 + 2 / freq)
    ch5 = run_joint_task(plant, JointTask(controller="hierarchical", **common))
    pre = run_joint_task(plant, JointTask(controller="preview", **common))
    e5, ep = ch5.metrics["rms_angle_error_rad"], pre.metrics["rms_angle_error_rad"]
    assert ep < 0.1 * e5
    assert pre.metrics["saturated_fraction"] == 0.0  # never needed the limits
    assert pre.metrics["min_voltage_v"] >= 0.0 and pre.metrics["max_voltage_v"] <= 12.0


def test_floor_is_feasible_and_below_chapter_5():
    ref, cfg, _ = _sine(2.0, settle=0.3, periods=1)
    settle = 0.3
    fl = voltage_limited_floor(ref, cfg, t_from_s=settle, coarse_dt_s=0.01, solve_dt_s=0.002, iterations=3)
    assert np.all((fl.voltage_v >= 0.0) & (fl.voltage_v <= 12.0))
    assert list(fl.history) == sorted(fl.history, reverse=True) and fl.history[-1] < 0.01 * fl.history[0]
    ch5 = simulate_joint(HierarchicalController(TABLE2_JOINT), ref, config=cfg)
    assert fl.rms_angle_error_rad < run_metrics(ch5, settle).rms_angle_error_rad


def test_preview_controller_still_wins_with_model_error():
    from kinematics.studies.reproduce import mismatched_plant

    nominal = Plant()
    wrong = mismatched_plant(nominal, 0.10)
    common: dict[str, Any] = dict(task="sine", freq_hz=2.0, duration_s=2.5)
    ch5 = run_joint_task(wrong, JointTask(controller="hierarchical", **common), model=nominal)
    pre = run_joint_task(wrong, JointTask(controller="preview", **common), model=nominal)
    exact = run_joint_task(nominal, JointTask(controller="preview", **common))
    assert pre.metrics["rms_angle_error_rad"] < ch5.metrics["rms_angle_error_rad"] / 3
    assert pre.metrics["rms_angle_error_rad"] > 10 * exact.metrics["rms_angle_error_rad"]  # the error is real
