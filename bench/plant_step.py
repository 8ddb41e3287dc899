"""Accuracy of the chain simulator's plant step: ``simulate --plant-substeps N`` against a fine step.

Runs each case at 1, 10 and 100 plant steps per 1 ms control period (the pumps and controllers
are the same in all three: they run at 1 kHz) and prints, per case, the angle difference of the
1 ms and the 0.1 ms plant step from the 10 us one (RMS over the run and the largest, degrees),
and how far past its limit a joint went. Cases: the manipulator lying flat with weak bottom
pouches, whose weight swings its first joint onto its end stop; a pump step well inside the
limits, hanging as the design is mounted; and the
identified single joint (J = 1e-3 kg m^2) on the chain simulator, whose barely damped 6 Hz mode
shows the step's numerical damping. Numbers go to docs/model.md §8 (the plant step).
Run: .venv/bin/python bench/plant_step.py
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
CASES = (  # name, design, open-loop (top, bottom) pump volts, gravity direction
    ("manipulator lying flat, bottom pumps at 2 V: its weight strikes joint 1 on its stop", "manipulator_3dof",
     (0.0, 2.0), (0.0, 0.0, -1.0)),
    ("manipulator inside its limits (5 V, 2 V)", "manipulator_3dof", (5.0, 2.0), (1.0, 0.0, 0.0)),
    ("single joint, chain simulator (5 V, 2 V)", "single_joint", (5.0, 2.0), (0.0, -1.0, 0.0)),
)
DURATION_S = 3.0
SUBSTEPS = (1, 10, 100)


def run(design: str, volts: tuple[float, float], gravity: tuple[float, float, float]) -> dict[int, np.ndarray]:
    """Joint angles (T x n, rad) of the open-loop run at each plant step count."""
    from kinematics.jobs.chain_job import ChainJob, make_trajectory
    from kinematics.robot.chain import build_chain
    from kinematics.sim.chain import ChainSimConfig, simulate_chain
    from kinematics.sim.design_plant import chain_model
    from laminate.design.spec import load_design
    from laminate.layout.build import build_laminate

    laminate = build_laminate(load_design(DESIGNS / f"{design}.yaml"))
    model = chain_model(laminate, build_chain(laminate))
    job = ChainJob(task="via", controller="open-loop", duration_s=DURATION_S, via_deg=((0.0,) * model.chain.nq,),
                   voltages_v=volts, gravity_direction=gravity)
    trajectory = make_trajectory(model.chain, model, job)
    return {n: simulate_chain(model, trajectory, ChainSimConfig(plant_substeps=n, controller="open-loop", voltages_v=volts,
                                                                gravity_direction=gravity)).q_rad for n in SUBSTEPS}


def main() -> None:
    from kinematics.robot.chain import build_chain
    from laminate.design.spec import load_design
    from laminate.layout.build import build_laminate

    for name, design, volts, gravity in CASES:
        q = run(design, volts, gravity)
        chain = build_chain(build_laminate(load_design(DESIGNS / f"{design}.yaml")))
        fine = q[SUBSTEPS[-1]]
        past = np.maximum(fine - chain.upper_rad, chain.lower_rad - fine).max()
        print(f"{name}: deepest past a limit {math.degrees(max(past, 0.0)):.2f} deg (10 us step)")
        for n in SUBSTEPS[:-1]:
            err = np.degrees(q[n] - fine)
            print(f"  plant step {1 / n:g} ms vs 10 us: RMS {np.sqrt(np.mean(err**2)):.3f} deg, "
                  f"largest {np.abs(err).max():.3f} deg")


if __name__ == "__main__":
    main()
