"""The design's ``hardware:`` section: validated like the rest, with file, line and field."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import yaml

from conftest import REPO
from laminate.design.errors import DesignError
from laminate.design.hardware import BOARDS, Hardware
from laminate.design.spec import design_from_data, load_design

SINGLE = REPO / "designs/single_joint.yaml"
THREE = REPO / "designs/manipulator_3dof.yaml"


def _data(path=SINGLE) -> dict:
    return yaml.safe_load(path.read_text())


def _errors(data: dict) -> list[str]:
    with pytest.raises(DesignError) as info:
        design_from_data(data, "d.yaml")
    return [p.field + ": " + p.message for p in info.value.problems]


def test_shipped_designs_carry_a_bench_with_a_reference_per_joint():
    for path in (SINGLE, THREE):
        design = load_design(path)
        hw = design.hardware
        assert hw is not None and set(hw.joints) == {j.name for j in design.joints}
        assert all(w.reference is not None for w in hw.joints.values())
        # the analog burst fits the sampling interval at the link's baud
        assert hw.burst_s() * 1e3 < hw.sampling_interval_ms


def test_a_design_without_hardware_is_still_valid():
    data = _data()
    del data["hardware"]
    assert design_from_data(data).hardware is None


@pytest.mark.parametrize("board", sorted(BOARDS))
def test_every_pwm_pin_a_host_can_address_drives_a_pump_and_no_other_pin_does(board):
    pins = BOARDS[board]
    for pin in range(pins.total_pins):
        data = _data()
        data["hardware"]["board"] = board
        data["hardware"]["joints"]["joint"]["pump_pins"] = [pin, 3 if pin != 3 else 5]
        ok = pin in pins.pwm and pin <= 15
        if ok:
            design_from_data(data)
        else:
            errors = _errors(data)
            assert any("pump_pins[0]" in e for e in errors), (board, pin, errors)


def test_bad_wiring_is_located_and_explained():
    data = _data(THREE)
    joints = data["hardware"]["joints"]
    joints["j2"]["angle_pins"] = ["A0", "A6"]  # A0 is j1's
    joints["j3"]["pump_pins"] = [44, 8]  # PWM, but beyond the analog message
    errors = _errors(data)
    assert any(e.startswith("hardware.joints.j2.angle_pins[0]: A0 is already used by joint 'j1'") for e in errors), errors
    assert any("hardware.joints.j3.pump_pins[0]: pin 44 has PWM" in e for e in errors), errors


def test_unknown_and_unwired_joints_and_unknown_keys():
    data = _data(THREE)
    data["hardware"]["joints"]["j4"] = data["hardware"]["joints"].pop("j3")
    errors = _errors(data)
    assert any("no joint 'j4' in the design" in e for e in errors)
    assert any("'j3' have no wiring" in e for e in errors)
    data = _data()
    data["hardware"]["baudrate"] = 9600
    assert _errors(data) == ["hardware.baudrate: unknown key 'baudrate' (did you mean 'baud'?)"]


def test_a_sampling_interval_the_link_cannot_carry_is_refused():
    data = _data(THREE)
    data["hardware"]["sampling_interval_ms"] = 5
    (error,) = _errors(data)
    assert error.startswith("hardware.sampling_interval_ms: 15 analog inputs take 7.8 ms to report at 57600 baud")
    data["hardware"]["baud"] = 115200
    design_from_data(data)


def test_identified_sensor_and_pump_blocks_validate():
    data = _data()
    ident = data["linkage"]["chain"]["links"][0]["joint"]["identified"]
    ident["sensors"] = {"ct1_v_per_rad": -2.0, "ct2_v": 0.5, "cb1_v_per_rad": 2.0, "cb2_v": 0.5, "s_v0_v2": 1e-3, "s_v1_v2": 1e-3}
    ident["pump"] = {"a_p_psi_per_v": [[0.2, 0.0], [0.0, 0.2]]}
    design_from_data(data)
    bad = copy.deepcopy(data)
    bad["linkage"]["chain"]["links"][0]["joint"]["identified"]["pump"]["a_p_psi_per_v"] = [[0.2, 0.2], [0.2, 0.2]]
    (error,) = _errors(bad)
    assert "a_p_psi_per_v is singular" in error
    bad = copy.deepcopy(data)
    bad["linkage"]["chain"]["links"][0]["joint"]["identified"]["sensors"]["ct1_v_per_rad"] = 2.0
    (error,) = _errors(bad)
    assert "identified.sensors.ct1_v_per_rad" in error


def test_the_cli_reports_a_bad_pin_with_its_line(tmp_path):
    text = SINGLE.read_text().replace("pump_pins: [2, 3]", "pump_pins: [2, 22]")
    path = tmp_path / "rig.yaml"
    path.write_text(text)
    line = text.splitlines().index("      pump_pins: [2, 22]") + 1
    result = subprocess.run([sys.executable, "-m", "laminate", "check", str(path)], capture_output=True, text=True, check=False)
    assert result.returncode == 2
    assert f"{path}:{line}: hardware.joints.joint.pump_pins[1]: pin 22 cannot drive a pump" in result.stderr
    assert "Traceback" not in result.stderr


def test_hardware_model_on_its_own():
    hw = Hardware(joints={"j": {"angle_pins": ("A0", "A1"), "pressure_pins": ("A2", "A3"), "pump_pins": (9, 10)}})
    assert hw.analog_channels() == [0, 1, 2, 3]
