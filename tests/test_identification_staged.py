"""The staged identification experiment on robots the tool was not told: a probe, then the
program scaled to what it measured, played by ``laminate run``'s own loop on the emulator's plant
on a simulated clock (:mod:`kinematics.bench.sim_bench`: no real time). Plants 40 % off the design
in every value, limits 15 deg off in both directions, single joint and 3-DOF under gravity."""

from __future__ import annotations

import numpy as np
import pytest

from bench_support import laminate
from conftest import DESIGNS
from kinematics.bench.experiment import identification_program
from kinematics.bench.log import log_text
from kinematics.bench.model import bench_model
from kinematics.bench.plant_file import PlantFile
from kinematics.bench.program import read_program
from kinematics.bench.sim_bench import off_plant, run_program_simulated
from kinematics.bench.staging import PROBE_SCALES
from kinematics.bench.virtual_plant import truth_of
from laminate.design.spec import load_design


def test_the_simulated_bench_runs_the_loop_to_the_programs_end_and_logs_every_frame():
    model = bench_model(load_design(DESIGNS / "single_joint.yaml"))
    program = identification_program(1, model.hardware.supply_v, scales=(PROBE_SCALES,))
    log, outcome = run_program_simulated(model, truth_of(model, PlantFile()), program)
    period = model.hardware.sampling_interval_ms * 1e-3
    assert outcome.stop_reason is None and outcome.pumps_zeroed
    assert log.t_s[-1] == pytest.approx(program.duration_s - period, abs=period)
    assert np.allclose(np.diff(log.t_s), period)  # the board's clock: every frame, none lost
    assert np.allclose(log.volts[:, 0], [program.at(t)[0] for t in log.t_s])  # what the loop sent: the program
    # and the plant felt it: the pressures follow the pumps
    assert log.pressure_psi[-1, 0].min() > 0.2 and log.pressure_psi[0, 0].max() < 0.05


@pytest.mark.parametrize("design, factor, shift_deg", [
    ("single_joint", 1.4, 15.0), ("single_joint", 0.6, -15.0),
    ("manipulator_3dof", 1.4, -15.0), ("manipulator_3dof", 0.6, 15.0),
])
def test_the_staged_program_never_trips_a_safety_limit(design, factor, shift_deg, tmp_path):
    path = DESIGNS / f"{design}.yaml"
    model = bench_model(load_design(path))
    truth = truth_of(model, off_plant(model, factor, shift_deg))
    n = len(model.names)
    probe_log, probe = run_program_simulated(model, truth, identification_program(n, model.hardware.supply_v,
                                                                                  scales=(PROBE_SCALES,) * n))
    assert probe.stop_reason is None
    (tmp_path / "probe.csv").write_text(log_text(probe_log))
    done = laminate("experiment", path, "--kind", "identify", "--probe", tmp_path / "probe.csv", "-o", tmp_path / "program.csv")
    assert done.returncode == 0, done.stderr
    assert "not scaled" not in done.stderr and "sweep ratio" in done.stdout
    program = read_program(tmp_path / "program.csv", model.names, model.hardware.supply_v)
    log, outcome = run_program_simulated(model, truth, program)
    assert outcome.stop_reason is None, outcome.stop_reason
    assert log.t_s[-1] >= program.duration_s - 0.1


def test_the_nominal_program_trips_where_the_staged_one_does_not():
    """The issue's plant: c_k0 -28 %, c_k1 +22 %, limits -78/+84 deg against the design's +-90."""
    model = bench_model(load_design(DESIGNS / "single_joint.yaml"))
    j = model.joints[0]
    plant = PlantFile.model_validate({"joints": {"joint": {
        "c_k0_nm_per_rad_psi": 0.72 * j.c_k0_nm_per_rad_psi, "c_k1_nm_per_rad_psi": 1.22 * j.c_k1_nm_per_rad_psi,
        "theta_min_deg": -78.0, "theta_max_deg": 84.0}}})
    truth = truth_of(model, plant)
    from kinematics.bench.staging import measure_probe, scaled

    probe_log, _ = run_program_simulated(model, truth, identification_program(1, model.hardware.supply_v, scales=(PROBE_SCALES,)))
    staged = identification_program(1, model.hardware.supply_v, scales=scaled(model, measure_probe(model, probe_log)))
    _, outcome = run_program_simulated(model, truth, staged)
    assert outcome.stop_reason is None
    _, nominal = run_program_simulated(model, truth_of(model, PlantFile()), identification_program(1, model.hardware.supply_v))
    assert nominal.stop_reason is not None and "safety stop" in nominal.stop_reason  # even on the design's own values


def test_standard_errors_cover_the_truth_on_correlated_residuals():
    """A mean fitted to AR(1) noise (rho 0.95, as a slow model error leaves in a log): the error
    taken as independent would hold the truth within 3 standard errors about half the time."""
    from kinematics.bench.identify.stats import standard_errors

    rng = np.random.default_rng(0)
    rho, n, inside = 0.95, 2000, 0
    for _ in range(200):
        e = np.empty(n)
        e[0] = rng.standard_normal()
        for k in range(1, n):
            e[k] = rho * e[k - 1] + rng.standard_normal()
        residuals = e - e.mean()  # the fitted mean's residuals
        (stderr,) = standard_errors(np.ones((n, 1)), residuals)
        inside += abs(e.mean()) <= 3 * stderr
    assert inside >= 0.9 * 200


def test_a_run_stopped_by_a_safety_limit_is_identified_and_says_what_it_covered(tmp_path):
    """The nominal program stops the single joint in its chirp (its own design values); the log
    up to the stop still gives c_k, and identify says the chirps are missing. Its sweeps reach
    about 60 % of the way to the limits, so the fitted limits are extrapolations: not written."""
    import json
    import os
    import shutil

    design = tmp_path / "single_joint.yaml"
    shutil.copy(DESIGNS / "single_joint.yaml", design)
    model = bench_model(load_design(design))
    log, outcome = run_program_simulated(model, truth_of(model, PlantFile()), identification_program(1, model.hardware.supply_v))
    assert outcome.stop_reason is not None and "safety stop" in outcome.stop_reason
    (tmp_path / "log.csv").write_text(log_text(log))
    done = laminate("identify", design, tmp_path / "log.csv", "-o", tmp_path / "id", "--write",
                    env={**os.environ, "COLUMNS": "200"})
    assert done.returncode == 0, done.stderr
    assert "holds only part of the identification program" in done.stderr and "chirps" in done.stderr
    assert "extrapolated, not written by --write without --force" in done.stderr
    result = json.loads((tmp_path / "id" / "identify.json").read_text())
    parts = result["program"]["log.csv"]
    assert parts["sweeps"] == 1.0 and parts["steps"] == 1.0 and 0.0 < parts["chirps"] < 1.0
    joint = model.joints[0]
    assert result["joints"]["joint"]["c_k0_nm_per_rad_psi"]["value"] == pytest.approx(joint.c_k0_nm_per_rad_psi, rel=0.05)
    coverage = result["coverage"]["joint"]
    assert set(coverage["extrapolated"]) == {"theta_min_deg", "theta_max_deg"}
    written = load_design(design).joints[0].identified
    assert written is not None and written.c_k0_nm_per_rad_psi is not None
    before = load_design(DESIGNS / "single_joint.yaml").joints[0].identified
    assert before is not None and (written.theta_min_deg, written.theta_max_deg) == (before.theta_min_deg, before.theta_max_deg)


def test_a_limit_beyond_the_pouch_geometrys_stroke_is_flagged_and_not_written():
    """The single joint's pouch binds at 92.7 deg; a fit that says 100 deg (a reference channel
    calibrated wrong, say) is flagged, and --write leaves it out unless forced."""
    from dataclasses import replace

    from kinematics.bench.identify.fit import beyond_geometry, flagged, identified_values, identify
    from kinematics.bench.identify.stats import Estimate
    from kinematics.bench.staging import measure_probe, scaled

    model = bench_model(load_design(DESIGNS / "single_joint.yaml"))
    truth = truth_of(model, PlantFile())
    probe_log, _ = run_program_simulated(model, truth, identification_program(1, model.hardware.supply_v, scales=(PROBE_SCALES,)))
    staged = identification_program(1, model.hardware.supply_v, scales=scaled(model, measure_probe(model, probe_log)))
    log, outcome = run_program_simulated(model, truth, staged)
    assert outcome.stop_reason is None
    (result,) = identify(model, [log])
    assert beyond_geometry(model, [result]) == {"joint": ()}  # the truth, +-90 deg, lies inside the stroke
    wrong = replace(result, values={**result.values, "theta_max_deg": Estimate(100.0, 0.5)},
                    coverage=replace(result.coverage, extrapolated=()))
    beyond = beyond_geometry(model, [wrong])
    assert beyond == {"joint": ("theta_max_deg",)}
    assert flagged(model, [wrong]) == beyond
    assert "theta_max_deg" not in identified_values([wrong], beyond)["joint"]
    assert identified_values([wrong])["joint"]["theta_max_deg"] == 100.0  # --force
