"""``laminate synthesize``'s speed: one trial of a 3-joint chain through every stage (validation,
layout and rules, sheet, joint physics, reach, hold, the closed-loop simulation), for both shipped
chain tasks, and the search's trials per second on one local Dask worker and on two.

Run: ``.venv/bin/python bench/synthesize.py``. The 3-joint chain is ``designs/manipulator_3dof.yaml``
(it passes every stage of the circle task, and all but the simulation of the reach task); each
trial is timed best of :data:`REPEATS`, after one warm-up (imports and numba's compiled plant).
The search runs :data:`SEARCH_TRIALS` trials of ``tasks/reach_hold_chain.yaml`` per worker count
(cluster start-up not counted: the clock starts once the workers are up). The issue's targets:
a trial <= 1.5 s, two workers >= 1.7x one.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the command line sets it, before numpy

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml

from laminate.app.synthesis.search import dask_client, open_study, run_search
from laminate.app.synthesis.task import load_task
from laminate.app.synthesis.trial import run_trial

REPO = Path(__file__).resolve().parents[1]
REPEATS = 3
SEARCH_TRIALS = 24
TASKS = ("reach_hold_chain.yaml", "track_circle_chain.yaml")


def trial_seconds(task_name: str) -> tuple[float, float, str]:
    """(wall s, CPU s, the stage it failed or 'feasible'), best of :data:`REPEATS`."""
    task = load_task(REPO / "tasks" / task_name)
    data = yaml.safe_load((REPO / "designs" / "manipulator_3dof.yaml").read_text())
    run_trial(task, data)
    results = [run_trial(task, data) for _ in range(REPEATS)]
    return min(r.seconds for r in results), min(r.cpu_s for r in results), results[-1].failed_stage or "feasible"


def trials_per_second(workers: int) -> float:
    task_file = REPO / "tasks" / TASKS[0]
    task = load_task(task_file)
    with dask_client(workers, None) as client:
        client.run(lambda: __import__("laminate.app.synthesis.trial"))  # every worker's imports before the clock
        study = open_study(task, "sqlite:///:memory:", "random", 0)
        start = time.perf_counter()
        run_search(study, task, str(task_file), SEARCH_TRIALS, client)
        return SEARCH_TRIALS / (time.perf_counter() - start)


def main() -> None:
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'task':<26} {'trial s':>8} {'CPU s':>6}  outcome (3-joint manipulator_3dof)")
    for name in TASKS:
        seconds, cpu, outcome = trial_seconds(name)
        print(f"{name:<26} {seconds:>8.2f} {cpu:>6.2f}  {outcome}")
    rates = {n: trials_per_second(n) for n in (1, 2)}
    print(f"search, {SEARCH_TRIALS} trials of {TASKS[0]}: 1 worker {rates[1]:.2f} trials/s, "
          f"2 workers {rates[2]:.2f} trials/s ({rates[2] / rates[1]:.2f}x); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
