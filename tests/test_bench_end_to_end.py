"""The bench end to end, no hardware: ``emulate`` simulates a plant the tool was never told
(20-40 % off the design in every value), ``experiment`` -> ``run --program`` -> ``identify``
recovers it, and ``run --task`` with the identified values tracks as the simulator predicts.

Real time: the two identification runs (60 s each) go side by side; the whole module takes about
two minutes on a quiet machine. Every wait is in multiples of a run measured first (:func:`bench_support.measure_pace`).
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from typing import Any

import pytest
import yaml

from bench_support import LAMINATE, Emulator, Pace, laminate, measure_pace, pumps_off, start_run
from conftest import DESIGNS, REPO
from kinematics.bench.experiment import DURATION_S
from kinematics.bench.tasks import LEAD_IN_S
from laminate.design.spec import load_design

TASK_S = 8.0  # the sine's length after the lead-in, s

PLANTS: dict[str, dict[str, Any]] = {
    "single_joint": {
        "joints": {"joint": {"c_k0_nm_per_rad_psi": 0.65, "c_k1_nm_per_rad_psi": 0.38, "c_b0_nms_per_rad_psi": 1.3e-4,
                             "c_b1_nms_per_rad_psi": 0.75e-4, "theta_min_deg": -65.0, "theta_max_deg": 70.0}},
        "pump": {"k_p_psi_per_nm": 0.62, "b_m_nms_per_rad": 1.1},
        "sensors": {"top": {"slope_extension_v_per_rad": 2.5, "offset_v": 0.62},
                    "bottom": {"slope_extension_v_per_rad": 1.55, "offset_v": 0.39}},
    },
    "manipulator_3dof": {
        "joints": {
            "j1": {"c_k0_nm_per_rad_psi": 0.0014, "c_k1_nm_per_rad_psi": 0.00078, "theta_min_deg": -62.0, "theta_max_deg": 66.0},
            "j2": {"c_k0_nm_per_rad_psi": 0.0008, "c_k1_nm_per_rad_psi": 0.0013, "theta_min_deg": -58.0, "theta_max_deg": 70.0},
            "j3": {"c_k0_nm_per_rad_psi": 0.0013, "c_k1_nm_per_rad_psi": 0.0014, "theta_min_deg": -68.0, "theta_max_deg": 60.0},
        },
        "pump": {"k_p_psi_per_nm": 0.6},
        "sensors": {"top": {"slope_extension_v_per_rad": 2.4, "offset_v": 0.6}, "bottom": {"slope_extension_v_per_rad": 1.6}},
    },
}


def _design_values(name: str) -> dict[str, dict[str, float]]:
    from kinematics.bench.model import bench_model

    model = bench_model(load_design(DESIGNS / f"{name}.yaml"))
    return {n: {"c_k0_nm_per_rad_psi": j.c_k0_nm_per_rad_psi, "c_k1_nm_per_rad_psi": j.c_k1_nm_per_rad_psi,
                "theta_min_deg": math.degrees(j.theta_min_rad), "theta_max_deg": math.degrees(j.theta_max_rad)}
            for n, j in zip(model.names, model.joints, strict=True)}


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_the_plants_differ_from_the_designs_by_20_to_40_percent(name):
    design = _design_values(name)
    for joint, values in PLANTS[name]["joints"].items():
        for key in ("c_k0_nm_per_rad_psi", "c_k1_nm_per_rad_psi", "theta_min_deg", "theta_max_deg"):
            off = abs(values[key] / design[joint][key] - 1)
            assert 0.2 <= off <= 0.4, (name, joint, key, off)


@pytest.fixture(scope="module")
def pace(tmp_path_factory) -> Pace:
    root = tmp_path_factory.mktemp("pace")
    done = laminate("experiment", DESIGNS / "single_joint.yaml", "--kind", "identify", "-o", root / "program.csv")
    assert done.returncode == 0, done.stderr
    return measure_pace(DESIGNS / "single_joint.yaml", root / "program.csv", root)


@pytest.fixture(scope="module")
def identified(tmp_path_factory, pace):
    """Both shipped designs identified on their emulated plants: {name: (design copy, identify JSON)}."""
    root = tmp_path_factory.mktemp("bench")
    jobs = {}
    for name, plant in PLANTS.items():
        folder = root / name
        folder.mkdir()
        design = folder / f"{name}.yaml"
        shutil.copy(DESIGNS / f"{name}.yaml", design)
        (folder / "plant.yaml").write_text(yaml.safe_dump(plant))
        done = laminate("experiment", design, "--kind", "identify", "-o", folder / "program.csv")
        assert done.returncode == 0, done.stderr
        emulator = Emulator(design, folder / "emulator", folder / "plant.yaml")
        jobs[name] = (folder, design, emulator,
                      start_run(design, emulator.port, folder / "run", "--program", folder / "program.csv"))
    out = {}
    try:
        for folder, _, _, run in jobs.values():
            assert run.wait(timeout=pace.timeout(DURATION_S, len(jobs))) == 0, (folder / "run.err").read_text()
    finally:
        for _, _, emulator, run in jobs.values():
            if run.poll() is None:
                run.terminate()
                run.wait()
            emulator.close()
    # the nominal program's sweeps see about 60 % of each range: its limits are extrapolations of
    # (5), which --write takes only with --force (the staged experiment: tests/test_identification_staged.py)
    fits = {name: subprocess.Popen([*LAMINATE, "identify", str(design), str(folder / "run" / "log.csv"), "--json", "--write",
                                    "--force", "-o", str(folder / "identify")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   text=True, cwd=REPO)
            for name, (folder, design, _, _) in jobs.items()}
    for name, process in fits.items():
        stdout, stderr = process.communicate(timeout=pace.timeout(0.0, 2 * len(fits)))  # a fit costs about two runs
        assert process.returncode == 0, stderr
        folder, design, _, _ = jobs[name]
        out[name] = (folder, design, json.loads(stdout))
    return out


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_identify_recovers_the_plant(identified, name):
    folder, _design, result = identified[name]
    for joint, truth in PLANTS[name]["joints"].items():
        fitted = result["joints"][joint]
        for key in ("c_k0_nm_per_rad_psi", "c_k1_nm_per_rad_psi"):
            assert fitted[key]["value"] == pytest.approx(truth[key], rel=0.10), (joint, key, fitted[key])
            assert fitted[key]["stderr"] > 0
        for key in ("theta_min_deg", "theta_max_deg"):
            assert abs(fitted[key]["value"] - truth[key]) <= 3.0, (joint, key, fitted[key])
        # the sensor lines of (8) against the emulated sensors (the reference channel gives the angle)
        sensors = result["sensors"][joint]
        top = PLANTS[name]["sensors"]["top"]["slope_extension_v_per_rad"]
        assert sensors["ct1_v_per_rad"]["value"] == pytest.approx(-top, rel=0.05)
        # the pump's DC gain: k_p K_t b_m / (R_m b_m + K_t K_v) of the plant's pump
        pump = PLANTS[name]["pump"]
        b_m = pump.get("b_m_nms_per_rad", 1.0)
        gain = pump["k_p_psi_per_nm"] * 2.0 * b_m / (1.0 * b_m + 4.0)
        assert result["pump"][joint]["a_p_psi_per_v"][0][0]["value"] == pytest.approx(gain, rel=0.08)
        assert result["pump"][joint]["top"]["dc_gain_psi_per_v"]["value"] == pytest.approx(gain, rel=0.05)
    assert {"identify.md", "identify.json", "static.png", "transients.png", "pump.png", "sensors.png"} <= {
        p.name for p in (folder / "identify").iterdir()}


def test_identify_write_keeps_the_file_and_sets_the_values(identified):
    _folder, design, result = identified["single_joint"]
    original = (DESIGNS / "single_joint.yaml").read_text().splitlines()
    written = design.read_text().splitlines()
    comments = [line for line in original if line.lstrip().startswith("#")]
    assert comments == [line for line in written if line.lstrip().startswith("#")]
    assert [line for line in written if line.startswith(("hardware:", "  joints:"))] == [
        "hardware:", "  joints:"]
    joint = load_design(design).joints[0].identified
    assert joint is not None
    assert joint.c_k0_nm_per_rad_psi == pytest.approx(result["joints"]["joint"]["c_k0_nm_per_rad_psi"]["value"], rel=1e-3)
    assert joint.sensors is not None and joint.pump is not None


@pytest.fixture(scope="module")
def tracked(identified, tmp_path_factory, pace):
    """``run --task sine`` (1 Hz, 8 s, the defaults of laminate simulate) on both identified
    designs, side by side: {name: (metrics, output folder, emulator)}."""
    root = tmp_path_factory.mktemp("task")
    jobs = {}
    for name, (folder, design, _) in identified.items():
        emulator = Emulator(design, root / name / "emulator", folder / "plant.yaml")
        jobs[name] = (emulator, start_run(design, emulator.port, root / name / "task", "--task", "sine", "--duration", TASK_S))
    out = {}
    try:
        for name, (emulator, run) in jobs.items():
            assert run.wait(timeout=pace.timeout(TASK_S + LEAD_IN_S, len(jobs))) == 0, (root / name / "task.err").read_text()
            assert emulator.wait_for(pumps_off, pace.timeout(2.0))
            out[name] = json.loads((root / name / "task" / "metrics.json").read_text()), root / name / "task"
    finally:
        for emulator, run in jobs.values():
            if run.poll() is None:
                run.kill()
                run.wait()
            emulator.close()
    return out


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_run_task_with_the_identified_values_tracks_as_the_simulator(tracked, name):
    metrics, folder = tracked[name]
    assert metrics["stopped"] is None and metrics["pumps_zeroed"]
    assert metrics["tracking"]["tracked_against"] == "reference channel"
    bench = metrics["tracking"]["rms_angle_error_rad"]
    simulated = metrics["simulated"]["rms_angle_error_rad"]  # the same task and bank, the design's values, no link
    assert bench <= 1.5 * simulated, (math.degrees(bench), math.degrees(simulated), metrics["timing"])
    rate = 1e3 / metrics["timing"]["sampling_interval_ms"]
    assert metrics["timing"]["loop_rate_hz"] == pytest.approx(rate, rel=0.05)
    assert metrics["controller_gains"]["controller"] == "model-based"
    log = (folder / "log.csv").read_text().splitlines()
    header = log[0].split(",")
    assert header[0] == "t_s" and any(c.endswith("_ref_rad") for c in header) and any(c.endswith("_des_rad") for c in header)
    plots = {"single_joint": {"tracking.png", "estimate.png", "pump.png"},
             "manipulator_3dof": {"joints.png", "pressures.png", "tip.png"}}
    assert plots[name] | {"metrics.json", "manifest.json", "log.csv"} <= {p.name for p in folder.iterdir()}


def test_emulator_first_line_is_the_port_and_it_holds_pwm_when_the_host_leaves(tmp_path, pace):
    emulator = Emulator(DESIGNS / "single_joint.yaml", tmp_path)
    try:
        import pyfirmata2
        from pyfirmata2 import pyfirmata2 as core

        core.BOARD_SETUP_WAIT_TIME = 1.5
        board = pyfirmata2.Board(emulator.port, pyfirmata2.BOARDS["arduino_mega"])
        assert board.firmware == "StandardFirmata.ino" and board.firmware_version == (2, 5)
        pin = board.get_pin("d:2:p")
        pin.write(0.5)
        assert emulator.wait_for(lambda s: s["pumps"]["2"]["value"] == 128, pace.timeout(2.0))
        board.sp.close()  # the host goes away without a word
        assert emulator.wait_for(lambda s: not s["connected"], pace.timeout(2.0))
        assert emulator.state()["pumps"]["2"] == {"mode": 3, "value": 128, "volts": pytest.approx(12 * 128 / 255, abs=1e-3)}
        # reconnecting resets the board (the auto-reset), which turns every pump off
        reconnect = f"import serial, time; s = serial.Serial('{emulator.port}'); time.sleep(0.5)"
        again = subprocess.run([sys.executable, "-c", reconnect], check=False, timeout=pace.timeout(0.5))
        assert again.returncode == 0
        assert emulator.wait_for(lambda s: s["pumps"]["2"]["value"] == 0, pace.timeout(2.0))
    finally:
        emulator.close()
