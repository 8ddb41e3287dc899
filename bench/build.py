"""Build generated chains of 1, 10, 50 and 100 joints and print wall time per build and per joint.

Run: ``.venv/bin/python bench/build.py``. "build" is the whole ``laminate build``: validate the
design, make the geometry, write every output file and the manifest (into a temporary folder).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from laminate.examples import chain_data  # noqa: E402
from laminate.geometry import build_laminate  # noqa: E402
from laminate.pipeline import write_outputs  # noqa: E402
from laminate.spec import design_from_data  # noqa: E402

JOINT_COUNTS = (1, 10, 50, 100)
REPEATS = 3


def time_build(n_joints: int) -> dict[str, float]:
    """Best-of-REPEATS seconds for each stage of one build."""
    best: dict[str, float] = {}
    data = chain_data(n_joints)
    for _ in range(REPEATS):
        times = {}
        t0 = time.perf_counter()
        design = design_from_data(data)
        times["validate"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        laminate = build_laminate(design)
        times["geometry"] = time.perf_counter() - t1
        t2 = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            write_outputs(laminate, Path(folder))
        times["files"] = time.perf_counter() - t2
        times["total"] = time.perf_counter() - t0
        best = {k: min(v, best.get(k, float("inf"))) for k, v in times.items()}
    return best


def main() -> None:
    print(f"{'joints':>6} {'validate s':>10} {'geometry s':>10} {'files s':>8} {'total s':>8} {'ms/joint':>9}")
    for n in JOINT_COUNTS:
        t = time_build(n)
        print(f"{n:>6} {t['validate']:>10.3f} {t['geometry']:>10.3f} {t['files']:>8.3f} {t['total']:>8.3f} {1000 * t['total'] / n:>9.1f}")


if __name__ == "__main__":
    main()
