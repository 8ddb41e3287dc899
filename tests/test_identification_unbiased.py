"""``laminate identify`` on robots it was not told (issue 21, item 5): the staged program played by
``laminate run``'s own loop on the emulator's plant on a simulated clock
(:mod:`kinematics.bench.sim_bench`), then every fit. Plants 40 % off the design in every value,
limits 15 deg off. What a user relies on: values near the truth with standard errors that hold
it, the damping as the one number the experiment identifies, ``--write`` that keeps what the
data did not measure (the layout's channels) and what a stopped run leaves usable."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from conftest import DESIGNS
from kinematics.bench.experiment import identification_program
from kinematics.bench.identify.fit import NO_PUMP, flagged, identified_values, identify, program_parts
from kinematics.bench.log import Log
from kinematics.bench.model import BenchModel, bench_model
from kinematics.bench.program import Program
from kinematics.bench.sim_bench import off_plant, run_program_simulated
from kinematics.bench.staging import PROBE_SCALES, measure_probe, scaled
from kinematics.bench.virtual_plant import Truth, truth_of
from laminate.design.spec import load_design


def staged_log(model: BenchModel, truth: Truth) -> Log:
    n = len(model.names)
    supply = model.hardware.supply_v
    probe_log, probe = run_program_simulated(model, truth, identification_program(n, supply, scales=(PROBE_SCALES,) * n))
    program = identification_program(n, supply, scales=scaled(model, measure_probe(model, probe_log)))
    log, run = run_program_simulated(model, truth, program)
    assert probe.stop_reason is None and run.stop_reason is None
    return log


def true_values(truth: Truth) -> list[dict[str, float]]:
    return [{"c_k0_nm_per_rad_psi": j.c_k0_nm_per_rad_psi, "c_k1_nm_per_rad_psi": j.c_k1_nm_per_rad_psi,
             "theta_min_deg": math.degrees(j.theta_min_rad), "theta_max_deg": math.degrees(j.theta_max_rad),
             "c_b_sum_nms_per_rad_psi": j.c_b0_nms_per_rad_psi + j.c_b1_nms_per_rad_psi} for j in truth.joints]


def test_the_3dof_under_gravity_is_identified_without_bias_and_its_standard_errors_hold_the_truth(tmp_path):
    """The 3-DOF with every value 1.4x the design's: c_k was 25 % off when the static map assumed
    the design's damping; and --write keeps each joint's layout channels under the identified pump."""
    design_file = tmp_path / "manipulator_3dof.yaml"
    shutil.copy(DESIGNS / "manipulator_3dof.yaml", design_file)
    model = bench_model(load_design(design_file))
    truth = truth_of(model, off_plant(model, 1.4, -15.0))
    results = identify(model, [staged_log(model, truth)])
    inside = total = 0
    for r, true in zip(results, true_values(truth), strict=True):
        assert "c_b0_nms_per_rad_psi" not in r.values  # the damping as its sum alone
        for key in ("c_k0_nm_per_rad_psi", "c_k1_nm_per_rad_psi"):
            assert r.values[key].value == pytest.approx(true[key], rel=0.05), (r.name, key)
        assert r.values["c_b_sum_nms_per_rad_psi"].value == pytest.approx(true["c_b_sum_nms_per_rad_psi"], rel=0.15)
        for key, t in true.items():
            e = r.values[key]
            total += 1
            inside += abs(e.value - t) <= 3 * e.stderr
    assert inside >= 0.8 * total
    from kinematics.robot.chain import build_chain
    from kinematics.sim.design_plant import chain_model
    from laminate.app.design_edit import write_identified
    from laminate.layout.build import build_laminate

    def channels(path: Path) -> tuple[list[tuple[float, float]], dict[str, dict[str, str]]]:
        laminate = build_laminate(load_design(path))
        m = chain_model(laminate, build_chain(laminate))
        return [(p.R_f_ns_per_m5, p.C_f_m5_per_n) for pair in m.pumps for p in pair], m.sources

    before, _ = channels(design_file)
    write_identified(load_design(design_file), identified_values(results, flagged(model, results)))
    after, sources = channels(design_file)
    written = load_design(design_file).joints
    assert all(j.identified is not None and j.identified.pump is not None for j in written)
    assert after == before and all(s["R_f"] == "geometry" for s in sources.values())
    for j, r in zip(written, results, strict=True):  # the sum, at the design's split
        ident = j.identified
        assert ident is not None and ident.c_b0_nms_per_rad_psi is not None and ident.c_b1_nms_per_rad_psi is not None
        damping = r.values["c_b_sum_nms_per_rad_psi"].value
        assert ident.c_b0_nms_per_rad_psi + ident.c_b1_nms_per_rad_psi == pytest.approx(damping, rel=1e-3)
        assert ident.c_b0_nms_per_rad_psi == pytest.approx(ident.c_b1_nms_per_rad_psi, rel=1e-3)


def test_the_single_joints_damping_sum_is_identified_within_its_errors():
    """The single joint (no gravity, light damping): its damping came out 1.9x the truth when the
    ADC's noise on the measured pressures shook the simulated link."""
    model = bench_model(load_design(DESIGNS / "single_joint.yaml"))
    truth = truth_of(model, off_plant(model, 1.4, -15.0))
    (r,) = identify(model, [staged_log(model, truth)])
    (true,) = true_values(truth)
    damping = r.values["c_b_sum_nms_per_rad_psi"]
    assert damping.value == pytest.approx(true["c_b_sum_nms_per_rad_psi"], rel=0.15)
    assert abs(damping.value - true["c_b_sum_nms_per_rad_psi"]) <= 3 * damping.stderr
    for key in ("c_k0_nm_per_rad_psi", "c_k1_nm_per_rad_psi"):
        assert r.values[key].value == pytest.approx(true[key], rel=0.01)


def test_a_run_stopped_in_its_sweeps_still_gives_the_static_map_and_writes_no_joint_it_would_move_to_table_2():
    """A 3-DOF run stopped 20 s in (as a safety stop leaves it): the sweeps give c_k, the ratio and
    the limits; no plateau means no pump map, and a joint without an identified: block written
    anyway would take Table 2's pump and channel, so --write leaves it out unless forced."""
    model = bench_model(load_design(DESIGNS / "manipulator_3dof.yaml"))
    truth = truth_of(model, off_plant(model, 0.6, 15.0))
    full = identification_program(3, model.hardware.supply_v)
    rows = full.t_s < 20.0
    log, outcome = run_program_simulated(model, truth, Program(full.t_s[rows], full.volts[rows]))
    assert outcome.stop_reason is None
    parts = program_parts(log)
    assert 0.7 < parts["sweeps"] < 1.0 and parts["steps"] == parts["chirps"] == 0.0
    results = identify(model, [log])
    for r, true in zip(results, true_values(truth), strict=True):
        assert r.pump_map is None and r.dynamic is None
        assert r.values["c_k0_nm_per_rad_psi"].value == pytest.approx(true["c_k0_nm_per_rad_psi"], rel=0.15)
        ratio = r.values["c_k1_nm_per_rad_psi"].value / r.values["c_k0_nm_per_rad_psi"].value
        assert ratio == pytest.approx(1.0, abs=0.15)
    skip = flagged(model, results)
    assert all(NO_PUMP in keys for keys in skip.values())
    assert identified_values(results, skip) == {}
    assert set(identified_values(results)) == set(model.names)  # --force


def test_every_limit_the_sweeps_did_not_reach_is_flagged_as_extrapolated():
    """On the single joint 40 % stiffer with its limits 15 deg up, the staged sweeps cover under
    90 % of the range: identify says how much, and each limit it fitted further than 5 deg beyond
    the samples is flagged (not written without --force)."""
    from kinematics.bench.identify.fit import DEG, EXTRAPOLATION_DEG

    model = bench_model(load_design(DESIGNS / "single_joint.yaml"))
    truth = truth_of(model, off_plant(model, 1.4, 15.0))
    (r,) = identify(model, [staged_log(model, truth)])
    seen = r.static.data[0] * DEG
    assert r.coverage.observed_deg == pytest.approx((float(seen.min()), float(seen.max())))
    assert r.coverage.fraction < 0.9
    past = {"theta_min_deg": seen.min() - r.values["theta_min_deg"].value,
            "theta_max_deg": r.values["theta_max_deg"].value - seen.max()}
    assert set(r.coverage.extrapolated) == {k for k, v in past.items() if v > EXTRAPOLATION_DEG}
    assert r.coverage.extrapolated
    written = identified_values([r], flagged(model, [r]))["joint"]
    assert not set(r.coverage.extrapolated) & set(written)
    assert np.isfinite(r.values["theta_max_deg"].stderr)


def test_identify_write_leaves_a_limit_beyond_the_pouch_geometry_out_unless_forced(tmp_path):
    """A single joint whose true upper limit, 100 deg, lies past its pouch's binding angle (92.7
    deg): ``identify`` flags it and ``--write`` keeps the design's value; ``--force`` writes it."""
    import json
    import os

    from bench_support import laminate
    from kinematics.bench.log import log_text
    from kinematics.bench.plant_file import PlantFile

    design = tmp_path / "single_joint.yaml"
    shutil.copy(DESIGNS / "single_joint.yaml", design)
    model = bench_model(load_design(design))
    truth = truth_of(model, PlantFile.model_validate({"joints": {"joint": {"theta_min_deg": -80.0, "theta_max_deg": 100.0}}}))
    (tmp_path / "log.csv").write_text(log_text(staged_log(model, truth)))
    env = {**os.environ, "COLUMNS": "200"}
    done = laminate("identify", design, tmp_path / "log.csv", "-o", tmp_path / "id", "--write", env=env)
    assert done.returncode == 0, done.stderr
    assert "theta_max_deg identified beyond the pouch geometry's stroke" in done.stderr
    assert "c_b_sum_nms_per_rad_psi is the damping's sum c_b0 + c_b1" in done.stdout  # the report: the damping, labelled
    result = json.loads((tmp_path / "id" / "identify.json").read_text())
    assert result["beyond_geometry"]["joint"] == ["theta_max_deg"]
    upper = result["joints"]["joint"]["theta_max_deg"]
    assert abs(upper["value"] - 100.0) < 3 * upper["stderr"] + 1.0
    written = load_design(design).joints[0].identified
    assert written is not None and written.theta_max_deg == 90.0  # the design's, kept
    assert written.c_k0_nm_per_rad_psi == pytest.approx(result["joints"]["joint"]["c_k0_nm_per_rad_psi"]["value"], rel=1e-3)
    forced = laminate("identify", design, tmp_path / "log.csv", "-o", tmp_path / "id", "--write", "--force", env=env)
    assert forced.returncode == 0, forced.stderr
    written = load_design(design).joints[0].identified
    assert written is not None and written.theta_max_deg == pytest.approx(upper["value"], abs=0.01)
