"""Benchmark: the default controller on designs nobody tuned for (issue 12's table).

Runs what ``laminate simulate DESIGN --task circle`` runs by default (gravity on) on the shipped
3-DOF design and on generated chains, and per-joint sines on a generated tree; prints the tip
RMS error (or joint RMS error), how far the estimate strays outside the joint limits, and the
wall time. Run: .venv/bin/python bench/control.py
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the design generators (test support)

from design_examples import chain_data, tree_data, varied_chain_data
from kinematics.jobs.chain_job import ChainJob, ChainTaskName, run_chain_job
from laminate.design.spec import Design, design_from_data, load_design
from laminate.layout.build import build_laminate

ROOT = Path(__file__).resolve().parents[1]


def designs() -> dict[str, tuple[Design, ChainTaskName]]:
    """Name -> (design, task) of each row of the table."""
    return {
        "shipped 3-DOF": (load_design(ROOT / "designs" / "manipulator_3dof.yaml"), "circle"),
        "2-joint arm": (design_from_data(chain_data(2, oblique=False)), "circle"),
        "4-joint, oblique axes, headings -25/+35 deg": (
            design_from_data(varied_chain_data(4, axes_deg={1: 70.0, 3: 70.0}, headings_deg={1: -25.0, 2: 35.0})), "circle"),
        "5-joint, axes alternating square/oblique": (design_from_data(chain_data(5)), "circle"),
        "6-joint tree, per-joint sines": (design_from_data(tree_data()), "sine"),
    }


def main() -> int:
    print(f"{'design':46s} {'task':7s} {'tip RMS mm':>10s} {'joint RMS rad':>13s} {'est. outside limits deg':>23s} "
          f"{'wall s':>7s}")
    for name, (design, task) in designs().items():
        laminate = build_laminate(design)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            payload, run = run_chain_job(laminate, ChainJob(task=task), Path(tmp), write_html=False)
            wall = time.perf_counter() - t0
        m = payload["metrics"]
        lower = np.array([payload["params"]["joints"][j]["theta_min"] for j in run.joint_names])
        upper = np.array([payload["params"]["joints"][j]["theta_max"] for j in run.joint_names])
        outside = np.maximum(lower - run.q_hat_rad, run.q_hat_rad - upper).max()
        tip = m.get("rms_tip_error_mm")
        print(f"{name:46s} {task:7s} {tip if tip is not None else math.nan:10.3f} {m['rms_angle_error_rad']:13.4f} "
              f"{max(0.0, math.degrees(outside)):23.1f} {wall:7.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
