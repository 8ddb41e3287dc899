"""Issue 12: control that works on any design.

Bounds stated here (and in the README): on generated chains of 2 to 6 joints (oblique axes, the
chain turning -25 and +35 deg) with gravity on, the default tip circle is tracked within 2 mm RMS
after the lead-in; every joint's dominant closed-loop poles lie between 1 and 2 Hz with at least
55 deg of phase margin and 10 dB of gain margin; the estimate never leaves the joint limits.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from design_examples import chain_data, control_chain_data
from kinematics.control.bank import make_controller_bank
from kinematics.control.design import PRESSURE_PHASE_MARGIN_DEG, design_pressure_loop
from kinematics.control.estimation import estimator_params_for
from kinematics.jobs.chain_job import ChainJob, make_trajectory
from kinematics.plant.chain_dynamics import gravity_vector
from kinematics.plant.pump import TABLE2_PUMP, PumpChannelParams
from kinematics.plant.sensors import DEFAULT_SENSORS
from kinematics.robot.chain import build_chain
from kinematics.sim import defaults
from kinematics.sim.chain import ChainSimConfig, controller_bank, simulate_chain
from kinematics.sim.chain_tasks import circle_task, points_task, sine_task, step_task
from kinematics.sim.design_plant import chain_model, thesis_channels
from kinematics.sim.errors import InfeasiblePath, TaskError
from laminate.app.cli import app
from laminate.design.spec import design_from_data, load_design
from laminate.layout.build import build_laminate

REPO = Path(__file__).resolve().parents[1]
ARM = REPO / "designs" / "manipulator_3dof.yaml"
runner = CliRunner()


def _model(data):
    """The chain and its model on Table 2's channel, the plant these bounds were set on (the
    layout's channels: tests/test_pneumatics.py)."""
    laminate = build_laminate(design_from_data(data))
    chain = build_chain(laminate)
    return chain, thesis_channels(chain_model(laminate, chain))


def assert_estimate_within_limits(run, chain) -> None:
    assert np.all(run.q_hat_rad >= chain.lower_rad - 1e-12) and np.all(run.q_hat_rad <= chain.upper_rad + 1e-12)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_default_circle_is_tracked_within_2_mm_on_generated_chains(n):
    chain, model = _model(control_chain_data(n))
    traj = circle_task(chain, 4.0, 1e-3, None, defaults.CIRCLE_FREQ_HZ, model.default_stiffness(),
                       model.strength(gravity_vector(True)))
    assert traj.placement is not None and "least gravity load" in traj.placement.reason
    run = simulate_chain(model, traj, ChainSimConfig())
    metrics = run.metrics()
    assert metrics["tracking_from_s"] == pytest.approx(2.0)
    assert metrics["rms_tip_error_mm"] < 2.0, metrics["rms_tip_error_mm"]
    assert_estimate_within_limits(run, chain)


@pytest.mark.parametrize("estimator", ["kalman", "bayes"])
def test_the_estimate_starts_at_the_first_reading_and_stays_within_the_limits(estimator):
    """Even on a chain that falls from flat at the start (the pumps need time to fill the pouches)
    and with the thesis's controller, which does not hold it up."""
    chain, model = _model(control_chain_data(5))
    traj = sine_task(chain, 1.0, 1e-3, np.full(chain.nq, 0.2), 1.0, model.default_stiffness())
    for controller in ("model-based", "hierarchical", "open-loop"):
        run = simulate_chain(model, traj, ChainSimConfig(estimator=estimator, controller=controller))
        assert_estimate_within_limits(run, chain)
        # the first estimate is the first reading (15): the flat laminate, within the sensor noise
        assert np.max(np.abs(run.q_hat_rad[0])) < 0.1
        if estimator == "kalman":  # Algorithm 1 is memoryless: it jumps wherever (5) does
            assert np.max(np.abs(np.diff(run.q_hat_rad, axis=0))) < 0.05, controller  # no spikes


def test_the_kalman_filter_estimates_better_than_algorithm_1():
    chain, model = _model(control_chain_data(4))
    traj = circle_task(chain, 2.0, 1e-3, None, 0.25, model.default_stiffness(), model.strength(gravity_vector(True)))
    kalman = simulate_chain(model, traj, ChainSimConfig(feedback="true")).metrics()
    bayes = simulate_chain(model, traj, ChainSimConfig(feedback="true", estimator="bayes")).metrics()
    assert kalman["rms_estimate_error_rad"] < 0.5 * bayes["rms_estimate_error_rad"]


def _bank_for(data):
    chain, model = _model(data)
    traj = sine_task(chain, 1.0, 1e-3, np.full(chain.nq, 0.1), 0.5, model.default_stiffness())
    return controller_bank(model, traj, ChainSimConfig())


def test_gains_follow_the_plant_and_the_bandwidth_stays_in_its_band():
    base = chain_data(3, oblique=False)
    longer = chain_data(3, oblique=False)
    for link in longer["linkage"]["chain"]["links"]:
        link["length_mm"] = 45.0  # more inertia about every axis
    wider = chain_data(3, oblique=False)
    for link in wider["linkage"]["chain"]["links"]:
        link["joint"]["pouch"]["width_mm"] = 12.0  # stiffer pouches
    banks = {name: _bank_for(data) for name, data in (("base", base), ("longer", longer), ("wider", wider))}
    loops = {name: [j["angle_loop"] for j in bank.gains_report()["joints"].values()] for name, bank in banks.items()}
    for name in ("longer", "wider"):
        changed = [(a["kp_nm_per_rad"], a["ki_nm_per_rad_s"], a["kd_nms_per_rad"]) != (b["kp_nm_per_rad"], b["ki_nm_per_rad_s"],
                                                                                      b["kd_nms_per_rad"])
                   for a, b in zip(loops[name], loops["base"], strict=True)]
        assert all(changed), name
    assert loops["longer"][0]["inertia_kg_m2"] > 1.5 * loops["base"][0]["inertia_kg_m2"]
    assert loops["longer"][0]["ki_nm_per_rad_s"] > loops["base"][0]["ki_nm_per_rad_s"]  # ki = J w^2 p3
    assert loops["wider"][0]["stiffness_nm_per_rad"] > loops["base"][0]["stiffness_nm_per_rad"]
    for data in (base, longer, wider, control_chain_data(6)):
        for joint in _bank_for(data).gains_report()["joints"].values():
            loop = joint["angle_loop"]
            assert 1.0 <= loop["target_bandwidth_hz"] <= 2.0
            poles = np.abs([complex(*p) for p in loop["poles_rad_s"]]) / (2 * math.pi)
            assert np.min(poles) == pytest.approx(loop["target_bandwidth_hz"], rel=1e-6)  # placed where said
            if loop["report"]["crossover_hz"] is not None:
                assert loop["report"]["phase_margin_deg"] >= 55.0 and loop["report"]["gain_margin_db"] >= 10.0


def test_pressure_loop_is_designed_from_the_pump():
    nominal = design_pressure_loop(TABLE2_PUMP, 1e-3)
    assert nominal.report.phase_margin_deg == pytest.approx(PRESSURE_PHASE_MARGIN_DEG, abs=1.0)
    assert nominal.report.gain_margin_db > 6.0 and nominal.ff_v_per_psi == pytest.approx(5.0)
    faster = design_pressure_loop(PumpChannelParams(L_m_h=0.2), 1e-3)  # half the inductance
    assert faster.kp_v_per_psi < nominal.kp_v_per_psi  # the same crossover takes less gain
    slower_rate = design_pressure_loop(TABLE2_PUMP, 4e-3)  # a 250 Hz loop has more delay
    assert slower_rate.report.crossover_hz is not None and nominal.report.crossover_hz is not None
    assert slower_rate.report.crossover_hz < 0.5 * nominal.report.crossover_hz


def test_controller_bank_interface_from_measured_signals():
    chain, model = _model(control_chain_data(3))
    n = chain.nq
    bank = make_controller_bank(chain.joint_names, model.actuators, np.full(n, 1e-5),
                                [estimator_params_for(DEFAULT_SENSORS)] * n, model.pumps, model.default_stiffness())
    volts_flat = np.full((2, n), [[0.5], [0.5]])  # both sensors at their offset: the joints are flat
    args = (volts_flat, np.zeros((2, n)), np.full(n, 0.3), model.default_stiffness(), np.zeros(n))
    first = bank.step(*args)
    assert first.shape == (2, n) and np.all((first >= 0.0) & (first <= 12.0))
    assert np.all(first[0] > first[1])  # to bend toward the top face, the top pumps work harder
    assert np.allclose(bank.theta_hat_rad, 0.0)
    for _ in range(50):
        bank.step(*args)
    integral = bank.state.copy()
    bank.reset()
    assert np.array_equal(bank.step(*args), first)  # reset forgets everything
    assert not np.array_equal(integral, bank.state)
    report = json.loads(json.dumps(bank.gains_report()))
    assert set(report["joints"]) == set(chain.joint_names)


def test_infeasible_paths_name_the_joint_the_time_and_the_torques():
    data = chain_data(3, oblique=False)
    for link in data["linkage"]["chain"]["links"]:
        link["length_mm"] = 60.0
        link["joint"]["identified"] = {"theta_min_deg": -25.0, "theta_max_deg": 25.0}  # cannot hang
    chain, model = _model(data)
    job = ChainJob(task="step", step_angle_deg=0.0, duration_s=1.0)
    with pytest.raises(InfeasiblePath) as err:
        make_trajectory(chain, model, job)
    e = err.value
    assert e.joint == "j1" and e.t_s == pytest.approx(0.0) and e.parameter == "step_angle_deg"
    assert e.needed_nm > e.available_nm > 0.0
    assert f"{e.needed_nm * 1e3:.3g} N mm" in str(e) and f"{e.available_nm * 1e3:.3g} N mm" in str(e)
    # the same arm without gravity is fine
    make_trajectory(chain, model, ChainJob(task="step", step_angle_deg=0.0, duration_s=1.0, gravity=False))


def test_an_infeasible_default_circle_exits_2_naming_joint_and_torques(tmp_path):
    data = chain_data(3, oblique=False)
    for link in data["linkage"]["chain"]["links"]:
        link["length_mm"] = 60.0
        link["joint"]["identified"] = {"theta_min_deg": -25.0, "theta_max_deg": 25.0}
    path = tmp_path / "heavy.yaml"
    path.write_text(yaml.safe_dump(data))
    res = runner.invoke(app, ["simulate", str(path), "--task", "circle", "--duration", "1", "-o", str(tmp_path / "o")])
    assert res.exit_code == 2
    err = " ".join(res.stderr.split())
    assert "joint 'j1' cannot follow the path" in err and "it needs" in err and "give at most" in err
    assert "kPa (2.4 psi)" in err and "Traceback" not in err and not (tmp_path / "o").exists()


def test_an_unreachable_point_is_reported_with_the_real_closest_distance():
    laminate = build_laminate(load_design(ARM))
    chain = build_chain(laminate)
    model = chain_model(laminate, chain)
    with pytest.raises(TaskError) as err:
        points_task(chain, 1.0, 1e-3, np.array([[1.0, 0.0, 0.0]]), model.default_stiffness())
    reach_mm = 1e3 * np.linalg.norm(np.asarray(chain.joints[0].origin_m))  # the chain is ~150 mm long
    assert err.value.parameter == "points_mm" and err.value.limit > 1000.0 - 200.0 - reach_mm
    assert "--" not in str(err.value)


def test_library_task_errors_name_parameters_not_flags():
    laminate = build_laminate(load_design(ARM))
    chain = build_chain(laminate)
    k = np.full(chain.nq, 1e-3)
    cases = [(lambda: step_task(chain, 1.0, 1e-3, np.full(3, 3.0), k), "step_angle_deg"),
             (lambda: sine_task(chain, 1.0, 1e-3, np.full(3, 3.0), 1.0, k), "amplitude_deg"),
             (lambda: circle_task(chain, 1.0, 1e-3, 1.0, 0.25, k), "radius_mm"),
             (lambda: step_task(chain, -1.0, 1e-3, np.zeros(3), k), "duration_s")]
    for make, parameter in cases:
        with pytest.raises(TaskError) as err:
            make()
        assert err.value.parameter == parameter and "--" not in str(err.value)


def test_every_simulation_writes_its_trajectory_as_data(tmp_path):
    out = tmp_path / "sim"
    res = runner.invoke(app, ["simulate", str(ARM), "--task", "circle", "--duration", "1", "--json", "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    payload = json.loads(res.stdout)
    assert payload["trajectory_csv"] == {"file": "trajectory.csv", "row_period_s": 0.01}
    with open(out / "trajectory.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 301  # 3 s (lead-in included) every 10 ms, and t = 0
    for joint in ("j1", "j2", "j3"):
        for column in ("q_rad", "q_des_rad", "q_est_rad", "p_top_psi", "p_bottom_psi", "v_top_v", "v_bottom_v"):
            assert f"{joint}_{column}" in rows[0]
    assert float(rows[100]["t_s"]) == pytest.approx(1.0)
    assert rows[0]["tip_x_des_mm"] == "" and rows[-1]["tip_x_des_mm"] != ""  # no desired tip in the lead-in
    final = {joint: float(rows[-1][f"{joint}_q_rad"]) for joint in ("j1", "j2", "j3")}
    assert final == pytest.approx(payload["metrics"]["final_angle_rad"])
    assert payload["gains"]["joints"]["j1"]["angle_loop"]["report"]["phase_margin_deg"] > 0
    single = tmp_path / "one"
    res = runner.invoke(app, ["simulate", str(REPO / "designs" / "single_joint.yaml"), "--duration", "0.5", "-o", str(single)])
    assert res.exit_code == 0, res.stderr
    header = (single / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t_s,joint_q_rad,joint_q_des_rad,joint_q_est_rad,joint_p_top_psi")


def test_command_line_defaults_are_the_librarys(tmp_path):
    import typer

    from kinematics.jobs.chain_job import ChainJob as Job
    from kinematics.sim.joint_tasks import JointTask

    group = typer.main.get_command(app)
    assert isinstance(group, typer.core.TyperGroup)
    params = {p.name: p for p in group.commands["simulate"].params if isinstance(p, typer.core.TyperOption)}
    help_of = {name: param.help or "" for name, param in params.items()}
    assert params["duration"].default == defaults.DURATION_S == Job.duration_s == JointTask.duration_s
    assert JointTask.voltages_v == Job.voltages_v == defaults.OPEN_LOOP_VOLTAGES_V
    assert f"default {defaults.OPEN_LOOP_VOLTAGES_V[0]:g},{defaults.OPEN_LOOP_VOLTAGES_V[1]:g}" in help_of["voltage"]
    for value in (defaults.SINE_FREQ_HZ, defaults.CIRCLE_FREQ_HZ):
        assert f"{value:g}" in help_of["freq"]
    for value in (defaults.JOINT_SINE_AMPLITUDE_DEG, defaults.CHAIN_SINE_AMPLITUDE_DEG):
        assert f"{value:g}" in help_of["amplitude"]
    for value in (defaults.JOINT_STEP_ANGLE_DEG, defaults.CHAIN_STEP_ANGLE_DEG):
        assert f"{value:g}" in help_of["step_angle"]
    assert "single joint" not in help_of["feedback"].split("(")[0]
    # the default gravity direction however spelled is the default
    runs = [runner.invoke(app, ["simulate", str(ARM), "--task", "sine", "--duration", "0.3", "--json", *extra,
                                "-o", str(tmp_path / str(i))]) for i, extra in enumerate(([], ["--gravity-dir", "0,0,-1.0"]))]
    assert all(r.exit_code == 0 for r in runs), [r.stderr for r in runs]
    assert json.loads(runs[0].stdout)["metrics"] == json.loads(runs[1].stdout)["metrics"]
