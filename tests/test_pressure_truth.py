"""One pressure truth: ``check`` (and the build's torque plot) show each joint's torques at the
pressure its pumps sustain, what the simulators plan with, the rating beside it."""

from __future__ import annotations

import json

import pytest
import yaml
from typer.testing import CliRunner

from conftest import DESIGNS
from design_examples import control_chain_data
from kinematics.robot.chain import build_chain
from kinematics.sim.design_plant import chain_model
from laminate.app.cli import app
from laminate.design.spec import design_from_data
from laminate.joint_physics.units import KPA_PER_PSI
from laminate.layout.build import build_laminate
from laminate.pneumatics.pumps import sustained_pressures_kpa

runner = CliRunner()


def _check(path) -> dict:
    result = runner.invoke(app, ["check", str(path), "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def test_check_rates_torque_at_the_pumps_pressure_first_and_the_rating_beside_it():
    report = _check(DESIGNS / "manipulator_3dof.yaml")
    for entry in report["joints"]:
        assert entry["torque_pressure"] == "pumps' largest sustained pressure"
        assert entry["torque_pressure_kpa"] == pytest.approx(2.4 * KPA_PER_PSI, rel=1e-5)  # Table 2's pumps at 12 V
        assert entry["rated_pressure_kpa"] == 35
        for side in ("top", "bottom"):  # the pouch's torque is linear in pressure
            assert entry["blocked_torque_nmm"][side] == pytest.approx(
                entry["blocked_torque_at_rating_nmm"][side] * entry["torque_pressure_kpa"] / 35, rel=1e-4)
            assert entry["blocked_torque_nmm"][side] < 0.5 * entry["blocked_torque_at_rating_nmm"][side]
    text = runner.invoke(app, ["check", "--verbose", str(DESIGNS / "single_joint.yaml")], env={"COLUMNS": "200"}).output
    assert "16.5 kPa pumps" in text and "35 kPa rating" in text


def test_the_pressure_check_shows_is_the_one_the_simulator_plans_with(tmp_path):
    data = control_chain_data(3)
    links = data["linkage"]["chain"]["links"]
    links[1]["joint"]["identified"] = {"pump": {"a_p_psi_per_v": [[0.3, 0.0], [0.0, 0.15]]}}
    path = tmp_path / "pumps.yaml"
    path.write_text(yaml.safe_dump(data))
    design = design_from_data(data)
    laminate = build_laminate(design)
    model = chain_model(laminate, build_chain(laminate))
    expected = dict(zip(model.chain.joint_names, model.p_max_psi * KPA_PER_PSI, strict=True))
    assert sustained_pressures_kpa(design) == pytest.approx(expected, rel=1e-12)
    shown = {e["name"]: e["torque_pressure_kpa"] for e in _check(path)["joints"]}
    assert shown == pytest.approx(expected, rel=1e-5)
    assert shown["j2"] == pytest.approx(0.15 * 12 * KPA_PER_PSI, rel=1e-5)


def test_checks_pump_numbers_are_the_pump_models():
    from kinematics.plant.pump import TABLE2_PUMP, V_MAX_V, dc_gain_psi_per_v
    from laminate.pneumatics.pumps import DEFAULT_PUMP_GAIN_PSI_PER_V, SUPPLY_V

    assert pytest.approx(dc_gain_psi_per_v(TABLE2_PUMP), rel=1e-12) == DEFAULT_PUMP_GAIN_PSI_PER_V
    assert SUPPLY_V == V_MAX_V
