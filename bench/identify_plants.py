"""Identification on plants the tool was not told, on a simulated clock: the staged experiment
(probe, then the program scaled to it) and ``laminate identify``'s fits, per plant.

Run: ``.venv/bin/python bench/identify_plants.py``. Each plant is the design with every stiffness,
damping and pump value 40 % off (times 1.4 or 0.6) and both limits moved 15 deg (up or down),
plus the issue's plant (c_k0 -28 %, c_k1 +22 %, limits -78/+84 deg). For each: whether the probe
or the staged program hit a safety stop, the largest error of each identified value over the
joints (c_k in %, limits in deg, the damping's sum c_b0 + c_b1 in %, the one damping value
``identify`` reports), the share of each joint's true range the run covered, how many of the
limits the quasi-static samples did not reach (fitted more than ``EXTRAPOLATION_DEG`` beyond them)
``identify`` flagged as extrapolated, and the share of true values (c_k0, c_k1, both limits, the
damping's sum) within 3 standard errors.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from kinematics.bench.experiment import identification_program
from kinematics.bench.identify.fit import DEG, EXTRAPOLATION_DEG, identify
from kinematics.bench.model import BenchModel, bench_model
from kinematics.bench.plant_file import PlantFile
from kinematics.bench.sim_bench import off_plant, run_program_simulated
from kinematics.bench.staging import PROBE_SCALES, measure_probe, scaled
from kinematics.bench.virtual_plant import truth_of
from laminate.design.spec import load_design

REPO = Path(__file__).resolve().parents[1]
PLANTS = (("single_joint", 1.4, 15.0), ("single_joint", 0.6, -15.0), ("single_joint", 1.4, -15.0),
          ("single_joint", 0.6, 15.0), ("single_joint", "issue", 0.0),
          ("manipulator_3dof", 1.4, -15.0), ("manipulator_3dof", 0.6, 15.0), ("manipulator_3dof", 1.4, 15.0))


def issue_plant(model: BenchModel) -> PlantFile:
    j = model.joints[0]
    return PlantFile.model_validate({"joints": {"joint": {
        "c_k0_nm_per_rad_psi": 0.72 * j.c_k0_nm_per_rad_psi, "c_k1_nm_per_rad_psi": 1.22 * j.c_k1_nm_per_rad_psi,
        "theta_min_deg": -78.0, "theta_max_deg": 84.0}}})


def one(design: str, factor: float | str, shift: float) -> str:
    model = bench_model(load_design(REPO / "designs" / f"{design}.yaml"))
    plant = issue_plant(model) if factor == "issue" else off_plant(model, float(factor), shift)
    truth = truth_of(model, plant)
    n = len(model.names)
    probe_log, probe = run_program_simulated(model, truth, identification_program(n, model.hardware.supply_v,
                                                                                  scales=(PROBE_SCALES,) * n))
    program = identification_program(n, model.hardware.supply_v, scales=scaled(model, measure_probe(model, probe_log)))
    log, run = run_program_simulated(model, truth, program)
    results = identify(model, [log])
    err = {"c_k0 %": 0.0, "c_k1 %": 0.0, "theta_min deg": 0.0, "theta_max deg": 0.0, "c_b sum %": 0.0}
    inside, total, covered, beyond, flagged = 0, 0, [], 0, 0
    for i, (r, j) in enumerate(zip(results, truth.joints, strict=True)):
        v = r.values
        true = {"c_k0_nm_per_rad_psi": j.c_k0_nm_per_rad_psi, "c_k1_nm_per_rad_psi": j.c_k1_nm_per_rad_psi,
                "theta_min_deg": math.degrees(j.theta_min_rad), "theta_max_deg": math.degrees(j.theta_max_rad),
                "c_b_sum_nms_per_rad_psi": j.c_b0_nms_per_rad_psi + j.c_b1_nms_per_rad_psi}
        err["c_k0 %"] = max(err["c_k0 %"], 100 * abs(v["c_k0_nm_per_rad_psi"].value / true["c_k0_nm_per_rad_psi"] - 1))
        err["c_k1 %"] = max(err["c_k1 %"], 100 * abs(v["c_k1_nm_per_rad_psi"].value / true["c_k1_nm_per_rad_psi"] - 1))
        err["theta_min deg"] = max(err["theta_min deg"], abs(v["theta_min_deg"].value - true["theta_min_deg"]))
        err["theta_max deg"] = max(err["theta_max deg"], abs(v["theta_max_deg"].value - true["theta_max_deg"]))
        err["c_b sum %"] = max(err["c_b sum %"], 100 * abs(v["c_b_sum_nms_per_rad_psi"].value
                                                          / true["c_b_sum_nms_per_rad_psi"] - 1))
        seen = r.static.data[0] * DEG
        for key, past in (("theta_min_deg", seen.min() - v["theta_min_deg"].value),
                          ("theta_max_deg", v["theta_max_deg"].value - seen.max())):
            beyond += past > EXTRAPOLATION_DEG
            flagged += past > EXTRAPOLATION_DEG and key in r.coverage.extrapolated
        for key, t in true.items():
            total += 1
            inside += abs(v[key].value - t) <= 3 * v[key].stderr
        angle = log.reference_rad[:, i]
        covered.append((np.nanmax(angle) - np.nanmin(angle)) / (j.theta_max_rad - j.theta_min_rad))
    label = f"{design} {'issue' if factor == 'issue' else f'x{factor} {shift:+.0f} deg'}"
    stops = "yes" if probe.stop_reason or run.stop_reason else "no"
    return (f"| {label} | {stops} | " + " | ".join(f"{e:.1f}" for e in err.values())
            + f" | {min(covered):.0%}-{max(covered):.0%} | {flagged}/{beyond} | {inside}/{total} |")


def main() -> None:
    print("| plant | safety stop | " + " | ".join(("c_k0 %", "c_k1 %", "theta_min deg", "theta_max deg", "c_b sum %"))
          + " | range covered | extrapolated limits flagged | within 3 SE |")
    print("|---" * 10 + "|")
    for design, factor, shift in PLANTS:
        print(one(design, factor, shift), flush=True)


if __name__ == "__main__":
    main()
