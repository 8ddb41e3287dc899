"""Build generated chains of 1, 10, 50 and 100 joints and print wall time per build and per joint.

Run: ``.venv/bin/python bench/build.py``. "build" is the whole ``laminate build``: validate the
design, make the geometry, run the design-rule check, write every output file and the manifest
(into a temporary folder).

Then whole ``laminate build`` processes, as a user runs them (interpreter start, imports, every
step, the manifest, the output folder): the shipped 3-DOF design and generated 20- and 100-joint
chains, median of several runs beside the targets of issue 13 (``bench/build.py whole`` runs only
these). They run with Python's bytecode cached, as an installed laminate runs (pip writes the
.pyc files; this machine sets PYTHONDONTWRITEBYTECODE, which would make every run compile every
module of the project again, ~0.1 s): the cache goes to a temporary folder
(PYTHONPYCACHEPREFIX) that the untimed warm-up run fills. ``bench/build.py whole --no-cache``
measures without it.

The geometry is also timed stage by stage (each stage is a pure function of the previous one's
frozen result, so each is re-run on its own): the flat linkage, the joint regions, the lane
plan (ports, corridors, pouch places), the routes (channels, labels) and the layers (every
path, kerf, bridges). The last table gives how each stage grows with the joint count: the
exponent b of t ~ n^b fitted between consecutive joint counts (1 is linear).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the design generators (test support)

import itertools
import math
import os
import resource
import statistics
import subprocess

import yaml
from processes import bytecode_env

from design_examples import chain_data
from laminate.app.cli.common import without_cycle_collection
from laminate.app.pipeline import BuildContext, write_outputs
from laminate.design.spec import design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.lanes.lanes import plan_lanes
from laminate.layout.layers.assemble import build_layers
from laminate.layout.linkage.links import build_linkage
from laminate.layout.regions.joint_regions import build_regions
from laminate.layout.routes.channels import route_channels

STAGES = ("linkage", "regions", "lanes", "routes", "layers")

JOINT_COUNTS = (1, 10, 50, 100)
REPEATS = 3


def time_build(n_joints: int) -> dict[str, float]:
    """Best-of-REPEATS seconds for each stage of one build (with the cycle collector off, as
    ``laminate build`` runs)."""
    with without_cycle_collection():
        return _time_build(n_joints)


def _time_build(n_joints: int) -> dict[str, float]:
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
        t_drc = time.perf_counter()
        context = BuildContext(laminate)
        results = context.rule_results  # the preview's DRC layer reads these from the context
        times["drc"] = time.perf_counter() - t_drc
        assert not [r.rule for r in results if r.status == "fail"], f"chain_{n_joints} fails its design rules"
        t2 = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            write_outputs(context, Path(folder))
        times["files"] = time.perf_counter() - t2
        times["total"] = time.perf_counter() - t0
        times.update(stage_times(design))  # not part of the build: outside "total"
        best = {k: min(v, best.get(k, float("inf"))) for k, v in times.items()}
    return best


def stage_times(design) -> dict[str, float]:
    """Seconds of each geometry stage, run again one by one."""
    t0 = time.perf_counter()
    linkage = build_linkage(design)
    t1 = time.perf_counter()
    regions = build_regions(design, linkage)
    t2 = time.perf_counter()
    plan = plan_lanes(regions)
    t3 = time.perf_counter()
    routes = route_channels(plan)
    t4 = time.perf_counter()
    build_layers(routes)
    t5 = time.perf_counter()
    return {"linkage": t1 - t0, "regions": t2 - t1, "lanes": t3 - t2, "routes": t4 - t3, "layers": t5 - t4}


REPO = Path(__file__).resolve().parents[1]
LAMINATE = Path(sys.executable).parent / "laminate"
WHOLE_RUNS = 5
# (label, design: a shipped file or a generated chain's joint count, target median s)
WHOLE_BUILDS: tuple[tuple[str, str | int, float], ...] = (
    ("3-DOF manipulator", "designs/manipulator_3dof.yaml", 0.6),
    ("20-joint chain", 20, 1.0),
    ("100-joint chain", 100, 1.5),
)


def _process_seconds(args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s: user + system) of one whole process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(args, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def whole_builds(runs: int = WHOLE_RUNS, cached: bool = True) -> None:
    """Median, fastest and slowest wall time and median CPU time of ``laminate build`` processes,
    after one untimed warm-up run each (which also fills the OS file cache and the bytecode cache)."""
    print(f"whole `laminate build` processes, {runs} runs each after one warm-up ({os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f}; bytecode {'cached' if cached else 'compiled every run'})")
    print(f"{'design':<20} {'median s':>9} {'min s':>6} {'max s':>6} {'CPU s':>6} {'target s':>9}")
    with tempfile.TemporaryDirectory() as folder:
        env = bytecode_env(Path(folder) / "pycache" if cached else None)
        for label, design, target in WHOLE_BUILDS:
            if isinstance(design, int):
                path = Path(folder) / f"chain_{design}.yaml"
                path.write_text(yaml.safe_dump(chain_data(design), sort_keys=False), encoding="utf-8")
            else:
                path = REPO / design
            args = [str(LAMINATE), "build", str(path), "-o", str(Path(folder) / "out"), "--force"]
            _process_seconds(args, env)
            times = [_process_seconds(args, env) for _ in range(runs)]
            wall = [w for w, _ in times]
            median = statistics.median(wall)
            mark = f"{target:.2f}" + ("" if median < target else " over")
            print(f"{label:<20} {median:>9.3f} {min(wall):>6.3f} {max(wall):>6.3f} "
                  f"{statistics.median(c for _, c in times):>6.3f} {mark:>9}")


def main() -> None:
    if sys.argv[1:2] == ["whole"]:
        whole_builds(cached="--no-cache" not in sys.argv)
        return
    print(f"{'joints':>6} {'validate s':>10} {'geometry s':>10} {'drc s':>7} {'files s':>8} {'total s':>8} {'ms/joint':>9}")
    rows = {}
    for n in JOINT_COUNTS:
        t = rows[n] = time_build(n)
        print(f"{n:>6} {t['validate']:>10.3f} {t['geometry']:>10.3f} {t['drc']:>7.3f} {t['files']:>8.3f} {t['total']:>8.3f} "
              f"{1000 * t['total'] / n:>9.1f}")
    print()
    print("geometry stages and DRC, seconds")
    print(f"{'joints':>6} " + " ".join(f"{s:>8}" for s in (*STAGES, "drc")))
    for n, t in rows.items():
        print(f"{n:>6} " + " ".join(f"{t[s]:>8.3f}" for s in (*STAGES, "drc")))
    print()
    print("growth exponent b (t ~ n^b) between consecutive joint counts")
    print(f"{'joints':>9} " + " ".join(f"{s:>8}" for s in (*STAGES, "drc", "total")))
    counts = list(rows)
    for a, b in itertools.pairwise(counts):
        exps = []
        for s in (*STAGES, "drc", "total"):
            ta, tb = rows[a][s], rows[b][s]
            exps.append(math.log(tb / ta) / math.log(b / a) if ta > 0 and tb > 0 else float("nan"))
        print(f"{a:>4}-{b:<4} " + " ".join(f"{e:>8.2f}" for e in exps))
    print()
    whole_builds()


if __name__ == "__main__":
    main()
