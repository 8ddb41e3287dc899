"""Warnings where results are weak (kinematics.sim.weak_results), what a joint without sensors is
simulated as, and what an infeasible task is told would pass (kinematics.jobs.feasible)."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from conftest import DESIGNS
from kinematics.jobs.chain_job import ChainJob, make_trajectory
from kinematics.robot.chain import build_chain
from kinematics.sim.design_plant import chain_model
from kinematics.sim.errors import TaskError
from kinematics.sim.weak_results import amplitude, task_frequency_hz
from laminate.app.cli import app
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

runner = CliRunner()
ARM = DESIGNS / "manipulator_3dof.yaml"


@pytest.fixture(scope="module")
def arm_table2(tmp_path_factory):
    """The shipped 3-DOF in the identified case (Table 2's channel): the plant of the issue's 3 Hz circle."""
    data = yaml.safe_load(ARM.read_text())
    for link in data["linkage"]["chain"]["links"]:
        link["joint"]["identified"] = {}
    path = tmp_path_factory.mktemp("arm") / "arm.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _blind(source, tmp_path, name="blind"):
    data = yaml.safe_load(source.read_text())
    data["sensor"] = {"faces": []}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _simulate(path, out, *args) -> dict:
    result = runner.invoke(app, ["simulate", str(path), "-o", str(out), "--json", *args])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_the_task_frequency_and_amplitude_of_a_sine_and_a_step():
    t = np.arange(4000) * 1e-3
    q = np.column_stack([0.3 * np.sin(2 * math.pi * 1.5 * t), np.full_like(t, 0.2)])
    assert task_frequency_hz(t, q) == pytest.approx([1.5, 0.0], abs=0.3)
    assert amplitude(q, np.zeros(2)) == pytest.approx(0.3, rel=1e-3)
    assert amplitude(q[:, 1:], np.zeros(1)) == pytest.approx(0.2)  # a hold: its distance from the start


def test_a_3_hz_tip_circle_on_the_3dof_warns(arm_table2, tmp_path):
    payload = _simulate(arm_table2, tmp_path / "fast", "--task", "circle", "--freq", "3", "--duration", "2")
    kinds = [w["kind"] for w in payload["warnings"]]
    assert kinds.count("bandwidth") == 3 and kinds[-1] == "error"
    for warning in payload["warnings"][:3]:
        assert warning["task_hz"] == pytest.approx(3.0, abs=0.5) and warning["bandwidth_hz"] < warning["task_hz"]
        gains = payload["gains"]["joints"][warning["joint"]]["angle_loop"]
        assert warning["bandwidth_hz"] == pytest.approx(gains["target_bandwidth_hz"])
    error = payload["warnings"][-1]
    assert error["rms_error"] == pytest.approx(payload["metrics"]["rms_tip_error_mm"])
    assert error["rms_error"] > 0.1 * error["amplitude"] and "likely cause: the task is faster" in error["message"]
    text = runner.invoke(app, ["simulate", str(arm_table2), "-o", str(tmp_path / "t"), "--force", "--task", "circle",
                               "--freq", "3", "--duration", "2"]).output
    assert "warning:" in text and "above its closed-loop bandwidth" in " ".join(text.split())


def test_a_feasible_slow_task_does_not_warn(arm_table2, tmp_path):
    payload = _simulate(arm_table2, tmp_path / "slow", "--task", "circle", "--duration", "4")
    assert payload["warnings"] == []
    assert payload["metrics"]["rms_tip_error_mm"] < 0.1 * payload["placement"]["radius_mm"]
    single = _simulate(DESIGNS / "single_joint.yaml", tmp_path / "one", "--task", "sine", "--freq", "0.1")
    assert single["warnings"] == []


def test_the_3dof_as_built_warns_on_its_default_circle(tmp_path):
    """Its film channels (laminate.pneumatics) put its angle loops below the circle's 0.25 Hz."""
    payload = _simulate(ARM, tmp_path / "built", "--task", "circle", "--duration", "4")
    kinds = [w["kind"] for w in payload["warnings"]]
    assert "bandwidth" in kinds and kinds[-1] == "error"
    assert all(j["sources"]["R_f"] == "geometry" for j in payload["params"]["joints"].values())


def _passes(laminate, job) -> bool:
    model = chain_model(laminate, build_chain(laminate))
    try:
        make_trajectory(model.chain, model, job)
    except TaskError:
        return False
    return True


def _named(message: str, flag: str) -> float:
    match = re.search(rf"{flag} (-?[\d.]+)", message)
    assert match, message
    return float(match.group(1))


@pytest.mark.parametrize("args", [("--task", "sine", "--amplitude", "60", "--freq", "4"),
                                  ("--task", "step", "--step-angle", "120")])
def test_an_infeasible_task_names_a_value_that_passes(arm_table2, tmp_path, args):
    result = runner.invoke(app, ["simulate", str(arm_table2), "-o", str(tmp_path / "x"), "--duration", "2", *args])
    assert result.exit_code == 2
    message = " ".join(result.output.split())
    assert "the largest that passes:" in message
    laminate = build_laminate(load_design(arm_table2))
    job = ChainJob(task=args[1], duration_s=2.0, amplitude_deg=60.0, step_angle_deg=120.0, freq_hz=4.0)
    assert not _passes(laminate, job)
    option = "--amplitude" if args[1] == "sine" else "--step-angle"
    value = _named(message, option)

    def sized(x: float) -> ChainJob:
        return replace(job, amplitude_deg=x) if option == "--amplitude" else replace(job, step_angle_deg=x)

    assert _passes(laminate, sized(value))
    assert not _passes(laminate, sized(value * 1.05))  # and it is near the largest
    if args[1] == "sine":  # the same amplitude at a lower frequency
        assert _passes(laminate, replace(job, freq_hz=_named(message, "--freq")))


def test_a_single_joint_step_past_its_limit_names_one_inside(tmp_path):
    result = runner.invoke(app, ["simulate", str(DESIGNS / "single_joint.yaml"), "-o", str(tmp_path / "x"),
                                 "--task", "step", "--step-angle", "120"])
    assert result.exit_code == 2
    value = _named(" ".join(result.output.split()), "--step-angle")
    assert 89.0 < value < 90.0
    assert _simulate(DESIGNS / "single_joint.yaml", tmp_path / "ok", "--task", "step", "--step-angle", str(value),
                     "--duration", "1")["reference"]["step_angle_rad"] == pytest.approx(math.radians(value))


def test_a_chain_without_sensors_runs_open_loop_on_its_angles_and_says_so(tmp_path):
    path = _blind(ARM, tmp_path)
    payload = _simulate(path, tmp_path / "sim", "--task", "sine", "--duration", "1")
    assert [w["kind"] for w in payload["warnings"]][:3] == ["sensing"] * 3
    assert payload["metrics"]["rms_estimate_error_rad"] is None
    assert all(j["sources"]["sensors"].startswith("none") for j in payload["params"]["joints"].values())
    rows = np.genfromtxt(tmp_path / "sim" / "trajectory.csv", delimiter=",", names=True)
    assert np.array_equal(rows["j1_q_est_rad"], rows["j1_q_des_rad"])  # no estimate: the controller acts on its reference


def test_a_single_joint_without_sensors_feeds_back_nothing(tmp_path):
    path = _blind(DESIGNS / "single_joint.yaml", tmp_path)
    payload = _simulate(path, tmp_path / "sim", "--task", "step", "--duration", "2")
    assert payload["feedback"] == "none" and payload["metrics"]["rms_estimate_error_rad"] is None
    assert payload["warnings"][0]["kind"] == "sensing"
    result = runner.invoke(app, ["simulate", str(path), "-o", str(tmp_path / "f"), "--feedback", "filter"])
    assert result.exit_code == 2 and "no angle sensors" in result.output


def test_run_refuses_a_task_it_cannot_sense(tmp_path):
    path = _blind(DESIGNS / "single_joint.yaml", tmp_path)
    result = runner.invoke(app, ["run", str(path), "--task", "sine", "--port", str(tmp_path / "no-board"),
                                 "-o", str(tmp_path / "run")])
    assert result.exit_code == 2
    text = " ".join(result.output.split())
    assert "no angle sensors" in text and "--program" in text and "Traceback" not in text
    assert not (tmp_path / "run").exists()
