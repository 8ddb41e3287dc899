"""``laminate simulate`` and ``laminate reproduce`` from the command line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from laminate.cli import app

REPO = Path(__file__).resolve().parents[1]
SINGLE = REPO / "designs" / "single_joint.yaml"
SYMBOLS = ("R_m", "L_m", "J_m", "K_t", "K_v", "b_m", "R_f", "C_f", "k_p", "J_pm",
           "c_k0", "c_k1", "c_b0", "c_b1", "theta_min", "theta_max")


def test_json_output_parses_and_has_the_keys(tmp_path):
    out = tmp_path / "sim"
    proc = subprocess.run(
        [sys.executable, "-m", "laminate", "simulate", str(SINGLE), "--controller", "hierarchical", "--task", "sine",
         "--freq", "1", "--amplitude", "20", "--duration", "3", "--json", "-o", str(out)],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)  # stdout carries the JSON only
    assert data["task"] == "sine" and data["controller"] == "hierarchical"
    m = data["metrics"]
    for key in ("rms_angle_error_rad", "rms_stiffness_error", "rms_estimate_error_rad", "final_angle_rad", "final_pressures"):
        assert key in m
    assert 0 < m["rms_angle_error_rad"] < 0.1 and len(m["final_pressures"]) == 2
    p = data["params"]
    for sym in SYMBOLS:
        assert sym in p and sym in p["units"]
    assert p["units"]["k_p"] == "psi/(N m)" and "psi" in p["unit_system"]
    assert p["b_m"] == 1.0 and "assumption" in p["sources"]["b_m"]
    assert data["reference"]["amplitude_rad"] == pytest.approx(0.349066, rel=1e-5)
    for name in data["outputs"]:
        assert (out / name).is_file()
    assert json.loads((out / "metrics.json").read_text())["metrics"] == m


def test_open_loop_reaches_the_pump_map_pressures(tmp_path):
    res = CliRunner().invoke(app, ["simulate", str(SINGLE), "--controller", "open-loop", "--voltage", "6,3",
                                   "--duration", "8", "--json", "-o", str(tmp_path / "o")])
    assert res.exit_code == 0, res.stderr
    m = json.loads(res.stdout)["metrics"]
    assert m["final_pressures"] == pytest.approx([1.2, 0.6], abs=2e-3)  # 0.2 psi/V
    assert m["rms_angle_error_rad"] is None and m["rms_stiffness_error"] is None
    assert m["final_stiffness_nm_per_rad"] == pytest.approx(0.5 * 1.2 + 0.5 * 0.6, abs=1e-3)
    # the undamped link still rings about the equilibrium (5), (1.2 - 0.6) / 1.8 * pi/2 = 0.52 rad
    assert 0.0 < m["final_angle_rad"] < 1.1


def test_default_output_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, ["simulate", str(SINGLE), "--duration", "0.5"])
    assert res.exit_code == 0, res.stderr
    assert (tmp_path / "out" / "single_joint" / "simulation" / "metrics.json").is_file()


@pytest.mark.parametrize("args, message", [
    (["/no/such/design.yaml"], "file not found"),
    ([str(SINGLE), "--controller", "open-loop", "--voltage", "6"], "--voltage"),
    ([str(SINGLE), "--controller", "open-loop", "--voltage", "a,b"], "--voltage"),
    ([str(SINGLE), "--controller", "open-loop", "--voltage", "13,1"], "[0, 12]"),
    ([str(SINGLE), "--task", "sine", "--amplitude", "120"], "joint limits"),
    ([str(SINGLE), "--duration", "-1"], "--duration"),
])
def test_bad_input_exits_2_with_a_message(tmp_path, args, message):
    res = CliRunner().invoke(app, ["simulate", *args, "-o", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert message in res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not (tmp_path / "x").exists()


def test_multi_joint_design_is_refused(tmp_path):
    text = SINGLE.read_text()
    import yaml

    data = yaml.safe_load(text)
    links = data["linkage"]["chain"]["links"]
    second = json.loads(json.dumps(links[0]))
    second["name"] = links[0]["name"] + "2"
    second["joint"]["name"] = links[0]["joint"]["name"] + "2"
    links.append(second)
    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(app, ["simulate", str(path), "-o", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert "multi-joint simulation not implemented yet" in res.stderr


def test_bad_input_in_a_subprocess_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "laminate", "simulate", str(SINGLE), "--voltage", "x,1", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "--voltage" in proc.stderr and "Traceback" not in proc.stderr


def test_reproduce_quick_writes_the_report(tmp_path):
    out = tmp_path / "rep"
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--design", str(SINGLE), "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    report = (out / "report.md").read_text()
    assert "Table 3" in report and "0.505" in report  # the thesis's value beside ours
    assert "Assumptions" in report and "b_m = 1" in report
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("(")[1].rstrip(")")).is_file()
    assert "Table 3" in res.stderr  # printed to the terminal too
    results = json.loads((out / "results.json").read_text())
    errs = [r["values"]["rms_angle_error_rad"] for r in results["table3"]]
    assert errs == sorted(errs)
