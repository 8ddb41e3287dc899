"""Benchmark: single-joint simulation speed and the whole reproduction.

Prints wall time and real-time factor (simulated seconds per wall second). Each benchmark is
one function registered in SECTIONS; a later issue adds multi-joint sections the same way.
Run: .venv/bin/python bench/simulate.py [section ...]
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the design generators (test support)

if TYPE_CHECKING:
    from kinematics.control.controllers import JointController
    from kinematics.control.reference import Reference

TARGET_REALTIME_FACTOR = 100.0  # single joint at 1 kHz: at least 100x faster than real time


def _best_of(n: int, fn: Callable[[], object]) -> float:
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _single_joint_bench(make_controller: Callable[[Reference], JointController]) -> dict[str, float]:
    """10 s of a 1 Hz, 30 degree sine at 1 kHz on the Table 2 plant (sensors and both estimators on)."""
    from kinematics.control.reference import sine_reference
    from kinematics.plant.pouch import TABLE2_JOINT
    from kinematics.sim.joint import SimConfig, initial_state_for_reference, simulate_joint

    sim_s = 10.0
    ref = sine_reference(sim_s, 1.0, 0.5236)
    cfg = SimConfig(**initial_state_for_reference(TABLE2_JOINT, 0.0, 1.0))
    wall = _best_of(3, lambda: simulate_joint(make_controller(ref), ref, config=cfg))
    return {"simulated_s": sim_s, "wall_s": wall, "realtime_factor": sim_s / wall, "steps": ref.t_s.size - 1}


def bench_single_joint_hierarchical() -> dict[str, float]:
    """The chapter 5 controller."""
    from kinematics.control.controllers import HierarchicalController
    from kinematics.plant.pouch import TABLE2_JOINT

    return _single_joint_bench(lambda ref: HierarchicalController(TABLE2_JOINT))


def bench_single_joint_preview() -> dict[str, float]:
    """The preview inverse-dynamics controller (feedforward precomputed in the run)."""
    from kinematics.control.preview import PreviewInverseController

    return _single_joint_bench(PreviewInverseController)


def bench_reproduction() -> dict[str, float]:
    """The whole `laminate reproduce` computation (no plotting)."""
    from kinematics.studies.reproduce import run_reproduction

    t0 = time.perf_counter()
    rep = run_reproduction()
    wall = time.perf_counter() - t0
    sim_s = sum(float(run.t_s[-1]) for run in rep.runs.values())
    return {"wall_s": wall, **{f"{k}_s": v for k, v in rep.timings_s.items()}, "named_runs_simulated_s": sim_s}


# Whole chain: the full step (pumps, channels, sensors, estimators, controllers, dynamics) should
# cost no more than this many bare `pin.aba` calls on the 20-joint chain.
TARGET_STEP_OVER_ABA = 10.0


def _chain_bench(laminate) -> dict[str, float]:
    """10 s at 1 kHz (after the 2 s lead-in) of the default (model-based) controllers and Kalman
    filters on a sine task, everything in the run counted: the path's inverse dynamics, the gain
    design and the loop."""
    import numpy as np
    import pinocchio as pin

    from kinematics.robot.chain import build_chain
    from kinematics.sim.chain import ChainSimConfig, simulate_chain
    from kinematics.sim.chain_tasks import sine_task
    from kinematics.sim.design_plant import chain_model

    model = chain_model(laminate, build_chain(laminate))
    chain = model.chain
    sim_s = 10.0
    traj = sine_task(chain, sim_s, 1e-3, np.full(chain.nq, 0.2), 0.5, model.default_stiffness())
    config = ChainSimConfig()
    wall = _best_of(2, lambda: simulate_chain(model, traj, config))
    steps = traj.t_s.size
    sim_s = float(traj.t_s[-1])  # the 2 s lead-in included
    data = chain.model.createData()
    q, v, tau = np.full(chain.nq, 0.1), np.zeros(chain.nq), np.zeros(chain.nq)
    n_aba = 20000
    t0 = time.perf_counter()
    for _ in range(n_aba):
        pin.aba(chain.model, data, q, v, tau)
    aba_us = (time.perf_counter() - t0) / n_aba * 1e6
    step_us = wall / steps * 1e6
    return {"joints": chain.nq, "simulated_s": sim_s, "wall_s": wall, "realtime_factor": sim_s / wall,
            "step_us": step_us, "aba_us": aba_us, "step_over_aba": step_us / aba_us}


def bench_chain_3dof() -> dict[str, float]:
    """The shipped 3-DOF manipulator."""
    from laminate.design.spec import load_design
    from laminate.layout.build import build_laminate

    root = Path(__file__).resolve().parents[1]
    return _chain_bench(build_laminate(load_design(root / "designs" / "manipulator_3dof.yaml")))


def bench_chain_20() -> dict[str, float]:
    """A generated 20-joint chain."""
    from design_examples import chain_design
    from laminate.layout.build import build_laminate

    return _chain_bench(build_laminate(chain_design(20)))


SECTIONS: dict[str, Callable[[], dict[str, float]]] = {
    "chain_3dof": bench_chain_3dof,
    "chain_20": bench_chain_20,
    "single_joint_hierarchical": bench_single_joint_hierarchical,
    "single_joint_preview": bench_single_joint_preview,
    "reproduction": bench_reproduction,
}


def main(argv: list[str]) -> int:
    """Run the named sections (all by default). A missed speed target is reported on stderr but
    does not fail the run: wall times on a shared 2-core machine vary by 2-3x with load."""
    names = argv or list(SECTIONS)
    for name in names:
        if name not in SECTIONS:
            print(f"unknown section {name!r}; known: {', '.join(SECTIONS)}", file=sys.stderr)
            return 2
        res = SECTIONS[name]()
        line = ", ".join(f"{k} {v:.4g}" for k, v in res.items())
        print(f"{name}: {line}")
        rtf = res.get("realtime_factor")
        if rtf is not None and name.startswith("single_joint") and rtf < TARGET_REALTIME_FACTOR:
            print(f"  below target: {rtf:.0f}x < {TARGET_REALTIME_FACTOR:.0f}x real time "
                  f"(load average {os.getloadavg()[0]:.1f})", file=sys.stderr)
        ratio = res.get("step_over_aba")
        if name == "chain_20" and ratio is not None and ratio > TARGET_STEP_OVER_ABA:
            print(f"  above target: a full step costs {ratio:.1f} bare aba calls > {TARGET_STEP_OVER_ABA:.0f} "
                  f"(load average {os.getloadavg()[0]:.1f})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
