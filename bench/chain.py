"""Time to build the Pinocchio chain and to write the URDF (with its meshes) for generated chains
of 3, 20 and 100 joints, plus forward kinematics and IK on the result.

Run: ``.venv/bin/python bench/chain.py``. The chains come from
``chain_design`` of tests/design_examples.py (straight chains, axes alternating across and oblique,
links widened for the channel lanes and the base for the port pads). Geometry
(``build_laminate``) is timed separately, since the chain starts from it.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TypeVar

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the design generators (test support)

from design_examples import chain_design
from kinematics.robot.chain import build_chain
from kinematics.robot.kinematics import sample_workspace, solve_ik, tip_position
from kinematics.robot.urdf import write_urdf
from laminate.layout.build import build_laminate

JOINT_COUNTS = (3, 20, 100)
REPEATS = 3
FK_CALLS = 200
IK_TARGETS = 5

T = TypeVar("T")


def best_of(fn: Callable[[], T], repeats: int = REPEATS) -> tuple[float, T]:
    """The shortest of ``repeats`` timed calls (s) and the last call's result."""
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        runs.append((time.perf_counter() - t0, result))
    return min(t for t, _ in runs), runs[-1][1]


def main() -> None:
    print(f"{'joints':>6} {'geometry s':>10} {'chain s':>8} {'urdf s':>8} {'urdf MB':>8} {'FK us':>7} {'IK ok':>6} {'IK ms':>7}")
    for n in JOINT_COUNTS:
        design = chain_design(n)
        t_geom, laminate = best_of(partial(build_laminate, design))
        t_chain, chain = best_of(partial(build_chain, laminate))
        with tempfile.TemporaryDirectory() as folder:
            t_urdf, _path = best_of(partial(write_urdf, laminate, chain, Path(folder)))
            size = sum(p.stat().st_size for p in Path(folder).rglob("*") if p.is_file()) / 1e6
        qs, targets = sample_workspace(chain, max(FK_CALLS, IK_TARGETS), seed=0)
        t0 = time.perf_counter()
        for q in qs[:FK_CALLS]:
            tip_position(chain, q)
        t_fk = (time.perf_counter() - t0) / FK_CALLS
        t0 = time.perf_counter()
        solved = sum(solve_ik(chain, target, seed=1).success for target in targets[:IK_TARGETS])
        t_ik = (time.perf_counter() - t0) / IK_TARGETS
        print(f"{n:>6} {t_geom:>10.3f} {t_chain:>8.3f} {t_urdf:>8.3f} {size:>8.2f} {1e6 * t_fk:>7.0f} "
              f"{solved:>3}/{IK_TARGETS:<2} {1e3 * t_ik:>7.1f}")


if __name__ == "__main__":
    main()
