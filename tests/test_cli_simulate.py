"""``laminate simulate`` and ``laminate reproduce`` from the command line."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from laminate.app.cli import app

REPO = Path(__file__).resolve().parents[1]
SINGLE = REPO / "designs" / "single_joint.yaml"
SYMBOLS = ("R_m", "L_m", "J_m", "K_t", "K_v", "b_m", "R_f", "C_f", "k_p", "J_pm",
           "c_k0", "c_k1", "c_b0", "c_b1", "theta_min", "theta_max")


def test_json_output_parses_and_has_the_keys(tmp_path):
    out = tmp_path / "sim"
    proc = subprocess.run(
        [sys.executable, "-m", "laminate", "simulate", str(SINGLE), "--controller", "hierarchical", "--task", "sine",
         "--freq", "1", "--amplitude", "20", "--duration", "3", "--json", "-o", str(out)],
        capture_output=True, text=True, cwd=tmp_path, timeout=120, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)  # stdout carries the JSON only
    assert data["task"] == "sine" and data["controller"] == "hierarchical"
    m = data["metrics"]
    for key in ("rms_angle_error_rad", "rms_stiffness_error", "rms_estimate_error_rad", "final_angle_rad",
                "final_pressures_kpa", "final_pressures_psi"):
        assert key in m
    assert 0 < m["rms_angle_error_rad"] < 0.1 and len(m["final_pressures_psi"]) == 2
    # kPa for people, psi beside it where the thesis's maps are identified in psi
    assert m["final_pressures_kpa"] == pytest.approx([p * 6.894757 for p in m["final_pressures_psi"]], rel=1e-6)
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
    assert m["final_pressures_psi"] == pytest.approx([1.2, 0.6], abs=2e-3)  # 0.2 psi/V
    assert m["rms_angle_error_rad"] is None and m["rms_stiffness_error"] is None
    assert m["final_stiffness_nm_per_rad"] == pytest.approx(0.5 * 1.2 + 0.5 * 0.6, abs=1e-3)
    # the undamped link still rings about the equilibrium (5), (1.2 - 0.6) / 1.8 * pi/2 = 0.52 rad
    assert 0.0 < m["final_angle_rad"] < 1.1


def test_default_output_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, ["simulate", str(SINGLE), "--duration", "0.5"])
    assert res.exit_code == 0, res.stderr
    assert (tmp_path / "out" / "single_joint_simulation" / "metrics.json").is_file()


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


ARM = REPO / "designs" / "manipulator_3dof.yaml"


def test_chain_tip_circle_writes_metrics_plots_and_animation(tmp_path):
    out = tmp_path / "sim"
    res = CliRunner().invoke(app, ["simulate", str(ARM), "--task", "circle", "--duration", "4", "--json", "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["task"] == "circle" and data["controller"] == "model-based" and data["estimator"] == "kalman"
    m = data["metrics"]
    assert set(m["rms_angle_error_rad_per_joint"]) == {"j1", "j2", "j3"}
    # the shipped design's film channels (laminate.pneumatics, R_f C_f 0.3-0.8 s) leave it 2.7 mm behind, and it
    # says so; on Table 2's 0.8 ms channel it is within 1 mm (tests/test_chain_simulation.py)
    assert 0 < m["rms_tip_error_mm"] < 4.0 and m["tracking_from_s"] == 2.0
    assert data["warnings"] and data["warnings"][-1]["kind"] == "error"
    assert m["min_voltage_v"] >= 0.0 and m["max_voltage_v"] <= 12.0
    assert data["params"]["joints"]["j1"]["sources"]["c_k0_nm_per_rad_psi"] == "geometry"
    for name in data["outputs"]:
        assert (out / name).is_file()
    html = (out / "simulation.html").read_text()
    assert "MeshCat.Viewer" in html and len(html) > 100_000
    assert json.loads((out / "metrics.json").read_text())["metrics"] == m


def test_chain_joint_tasks_and_points(tmp_path):
    for args in (["--task", "sine", "--freq", "0.5", "--no-gravity", "--controller", "hierarchical"],
                 ["--task", "via", "--via", "10,20,-10;0,30,10"],
                 ["--task", "points", "--points", "100,20,60;95,25,65"]):
        res = CliRunner().invoke(app, ["simulate", str(ARM), *args, "--duration", "2", "--json", "-o", str(tmp_path / args[1])])
        assert res.exit_code == 0, (args, res.stderr)
        m = json.loads(res.stdout)["metrics"]
        assert m["rms_angle_error_rad"] < 0.3
        assert ("rms_tip_error_mm" in m) == (args[1] == "points")


@pytest.mark.parametrize("args, message", [
    (["--controller", "angle"], "single-joint designs only"),
    (["--task", "points", "--points", "1000,0,0;0,0,1000"], "--points: point 1, (1000.00, 0.00, 0.00) mm, is out of reach"),
    (["--task", "points"], "--points"),
    (["--task", "via", "--via", "10,20"], "needs 3 numbers"),
    (["--task", "via", "--via", "120,0,0"], "outside its limits"),
])
def test_chain_bad_tasks_exit_2(tmp_path, args, message):
    res = CliRunner().invoke(app, ["simulate", str(ARM), *args, "--duration", "1", "-o", str(tmp_path / "x")])
    assert res.exit_code == 2, res.stdout
    assert message in res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not (tmp_path / "x").exists()


def test_bad_input_in_a_subprocess_has_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "laminate", "simulate", str(SINGLE), "--voltage", "x,1", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60, check=False)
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
    assert "Table 3" in res.stdout  # printed to the terminal too
    results = json.loads((out / "results.json").read_text())
    errs = [r["values"]["rms_angle_error_rad"] for r in results["table3"]]
    assert errs == sorted(errs)


def test_single_joint_without_identified_values_uses_its_geometry(tmp_path):
    import yaml

    data = yaml.safe_load(SINGLE.read_text())
    del data["linkage"]["chain"]["links"][0]["joint"]["identified"]
    path = tmp_path / "bare.yaml"
    path.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(app, ["simulate", str(path), "--task", "step", "--step-angle", "30", "--stiffness", "0.005",
                                   "--duration", "2", "--json", "-o", str(tmp_path / "o")])
    assert res.exit_code == 0, res.stderr
    params = json.loads(res.stdout)["params"]
    assert "pouch geometry" in params["sources"]["c_k0"] and "layers" in params["sources"]["J_pm"]
    assert params["c_k0"] < 0.05  # mm-scale pouches are far weaker than Table 2's 0.5
    assert 1e-9 < params["J_pm"] < 1e-5  # a gram-scale link, not Table 2's 1e-3 kg m^2


def test_reference_outside_the_limits_names_the_option_that_set_it(tmp_path):
    for task, option, angle in (("sine", "--amplitude", "200"), ("step", "--step-angle", "-95")):
        res = CliRunner().invoke(app, ["simulate", str(SINGLE), "--task", task, option, angle, "-o", str(tmp_path / task)])
        assert res.exit_code == 2
        err = " ".join(res.stderr.split())
        assert err.startswith(f"error: {option}:") and f"{float(angle):g} deg" in err
        assert "joint limits (-90.0, 90.0) deg" in err
        assert not (tmp_path / task).exists()


def test_amplitude_and_step_angle_are_separate_options(tmp_path):
    """--amplitude is the sine's, --step-angle the step's; each refused where it does not apply."""
    for task, option in (("step", "--amplitude"), ("sine", "--step-angle")):
        res = CliRunner().invoke(app, ["simulate", str(SINGLE), "--task", task, option, "10", "-o", str(tmp_path / task)])
        assert res.exit_code == 2 and f"{option}: not for --task {task}" in res.stderr
    res = CliRunner().invoke(app, ["simulate", str(SINGLE), "--task", "step", "--step-angle", "20", "--duration", "0.5",
                                   "--json", "-o", str(tmp_path / "ok")])
    assert res.exit_code == 0, res.stderr
    reference = json.loads(res.stdout)["reference"]
    assert reference["step_angle_rad"] == pytest.approx(math.radians(20))


def test_reproduce_writes_byte_identical_files(tmp_path):
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        res = CliRunner().invoke(app, ["reproduce", "--quick", "--design", str(SINGLE), "-o", str(out)])
        assert res.exit_code == 0, res.stderr
    names = sorted(p.name for p in outs[0].iterdir())
    assert names == sorted(p.name for p in outs[1].iterdir())
    assert {"report.md", "results.json"} <= set(names) and any(n.endswith(".png") for n in names)
    for name in names:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    assert "timings_s" not in json.loads((outs[0] / "results.json").read_text())


# --- the report's conclusions follow its numbers ------------------------------------------------


@pytest.fixture(scope="module")
def quick_reproduction():
    from kinematics.studies.reproduce import run_reproduction
    from kinematics.studies.results import QUICK_SETTINGS

    return run_reproduction(settings=QUICK_SETTINGS)


def _with(rows, **values):
    """Every row of ``rows`` with ``values`` replaced."""
    from dataclasses import replace

    return tuple(replace(r, **values) for r in rows)


def test_the_quick_reproduction_draws_the_thesis_conclusions(quick_reproduction):
    from kinematics.studies.claims import Floor, Level, Outcome, Robustness, Trend, claims_of
    from kinematics.studies.results import StepCase

    rep = quick_reproduction
    c = claims_of(rep)
    errs = [r.rms_angle_error_rad for r in rep.table3]
    assert errs == sorted(errs) and c.table3_trend is Trend.HOLDS
    assert all(r.rms_angle_error_rad < 0.5 * r.thesis_angle_rad for r in rep.table3) and c.table3_level is Level.MUCH_LOWER
    assert c.table3_growth_per_octave == pytest.approx((errs[-1] / errs[0]) ** (1 / math.log2(2.0 / 0.5)))
    assert c.step is Outcome.SETTLES and rep.step_result(StepCase.CHAPTER5).settling_time_s < 1.0
    assert rep.estimator.filter_rms_deg < rep.estimator.deterministic_rms_deg and c.filter_error_less
    assert c.thesis_beaten and c.preview_near_zero and c.robustness is not Robustness.ADVANTAGE_LOST
    assert c.floor is Floor.NEAR_ZERO_INSIDE_LIMITS and not c.voltage_limits_bind
    assert c.floor_worst_rad == max(r.floor_angle_rad for r in rep.floor) < 1e-3
    assert c.plant.pump_amplifies and c.plant.lightly_damped and c.plant.dc_gain_is_the_thesis_fit


def test_estimation_claims_follow_the_numbers(quick_reproduction):
    from dataclasses import replace

    from kinematics.studies.claims import Change, DynamicFilter, Side, claims_of
    from kinematics.studies.claims import FilterVsDeterministic as F

    rep = quick_reproduction
    det = rep.estimator.deterministic_rms_deg

    def claims(**values):
        return claims_of(replace(rep, estimator=replace(rep.estimator, **values)))

    assert claims(filter_rms_deg=0.6 * det).filter_vs_deterministic is F.BEATS_BY_MORE_THAN_THESIS
    assert claims(filter_rms_deg=0.95 * det).filter_vs_deterministic is F.BEATS_BY_LESS_THAN_THESIS
    worse = claims(filter_rms_deg=1.1 * det)
    assert worse.filter_vs_deterministic is F.DOES_NOT_BEAT and not worse.filter_error_less
    mismatch = claims(filter_rms_deg=0.5 * det, mismatched_filter_rms_deg=0.9 * det)
    assert mismatch.mismatch_effect is Change.SHRINKS and mismatch.mismatched_vs_thesis is Side.BELOW
    mismatch = claims(filter_rms_deg=0.9 * det, mismatched_filter_rms_deg=0.5 * det)
    assert mismatch.mismatch_effect is Change.GROWS and mismatch.mismatched_vs_thesis is Side.ABOVE
    t3 = rep.table3
    assert claims_of(replace(rep, table3=_with(t3, filter_estimate_deg=0.1, deterministic_estimate_deg=1.0))
                     ).dynamic_filter is DynamicFilter.WINS_EVERYWHERE
    assert claims_of(replace(rep, table3=_with(t3, filter_estimate_deg=2.0, deterministic_estimate_deg=1.0))
                     ).dynamic_filter is DynamicFilter.LOSES_EVERYWHERE
    mixed = (replace(t3[0], filter_estimate_deg=0.1, deterministic_estimate_deg=1.0),) + _with(
        t3[1:], filter_estimate_deg=2.0, deterministic_estimate_deg=1.0)
    c = claims_of(replace(rep, table3=mixed))
    assert c.dynamic_filter is DynamicFilter.MIXED
    assert c.filter_wins_hz == (t3[0].freq_hz,) and c.filter_loses_hz == tuple(r.freq_hz for r in t3[1:])


def test_tracking_and_floor_claims_follow_the_numbers(quick_reproduction):
    from dataclasses import replace

    from kinematics.studies.claims import Floor, Level, Robustness, Trend, Versus, claims_of

    rep = quick_reproduction
    high = tuple(replace(r, rms_angle_error_rad=1.0 - 0.1 * i) for i, r in enumerate(rep.table3))
    c = claims_of(replace(rep, table3=high))
    assert c.table3_trend is Trend.BROKEN and c.table3_level is Level.HIGHER
    c = claims_of(replace(rep, floor=_with(rep.floor, floor_angle_rad=0.2)))
    assert c.floor is Floor.REACHES and c.floor_worst_rad == 0.2 and c.voltage_limits_bind
    c = claims_of(replace(rep, floor=_with(rep.floor, floor_max_voltage_v=12.0)))
    assert c.floor is Floor.NEAR_ZERO_AT_LIMIT and c.voltage_limits_bind
    c = claims_of(replace(rep, ch4=_with(rep.ch4, rms_deg=1.0)))
    assert c.chapter4_vs_thesis is Versus.MATCHED
    assert c.chapter4_met_hz == tuple(sorted({r.freq_hz for r in rep.ch4 if r.thesis_rms_deg is not None}))
    assert claims_of(replace(rep, ch4=_with(rep.ch4, rms_deg=100.0))).chapter4_vs_thesis is Versus.NOT_REACHED
    worse = claims_of(replace(rep, beyond=_with(rep.beyond, preview_angle_rad=1.0),
                              robust=_with(rep.robust, preview_angle_rad=1.0)))
    assert not worse.thesis_beaten and worse.robustness is Robustness.ADVANTAGE_LOST and not worse.preview_near_zero


def test_the_report_says_what_the_claims_decide(quick_reproduction):
    """Each claim reaches report.md: change the numbers behind one and the report changes."""
    from dataclasses import replace

    from kinematics.studies.report import report_markdown

    rep = quick_reproduction
    base = report_markdown(rep, {})
    variants = {
        "estimator": replace(rep, estimator=replace(rep.estimator, filter_rms_deg=2 * rep.estimator.deterministic_rms_deg)),
        "table3": replace(rep, table3=tuple(replace(r, rms_angle_error_rad=1.0 - 0.1 * i) for i, r in enumerate(rep.table3))),
        "floor": replace(rep, floor=_with(rep.floor, floor_max_voltage_v=12.0)),
        "chapter 4": replace(rep, ch4=_with(rep.ch4, rms_deg=1.0)),
        "robust": replace(rep, robust=_with(rep.robust, preview_angle_rad=1.0)),
    }
    for name, changed in variants.items():
        assert report_markdown(changed, {}) != base, name
    for r in rep.table3:  # and it shows the numbers
        assert f"| {r.freq_hz:g} Hz |" in base
