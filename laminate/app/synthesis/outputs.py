"""What ``laminate synthesize`` writes from a finished study (read-only on the study):

- ``designs/NN_<name>.yaml``: the non-dominated feasible designs, best first objective first, as
  ordinary design files (``laminate check``, ``build`` and ``simulate`` take them);
- ``pareto.csv``: one row per such design, its objectives and simulation metrics at full precision;
- ``pareto.png``: every scored design in the first two objectives' plane;
- ``chosen/``: the first design's simulation (:func:`kinematics.jobs.chain_job.run_chain_job`, the
  files ``laminate simulate`` writes) and its ``workspace.png``.

``report.md`` is :mod:`laminate.app.synthesis.report`'s.
"""

from __future__ import annotations

import csv
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import yaml

from laminate.app.synthesis.pareto_plot import pareto_canvas
from laminate.app.synthesis.task import Task
from laminate.app.synthesis.trial import DIRECTIONS, simulate_command, simulation_job

METRICS = ("rms_tip_error_mm", "max_tip_error_mm", "rms_angle_error_rad", "max_voltage_v")
"""The simulation's metrics (``metrics.json``) copied into ``pareto.csv``."""


@dataclass(frozen=True)
class Chosen:
    """A written design: its file (relative to the output folder) and its trial."""

    file: str
    trial: optuna.trial.FrozenTrial


def _dominates(a: list[float], b: list[float], signs: list[float]) -> bool:
    return all(s * x <= s * y for x, y, s in zip(a, b, signs, strict=True)) and a != b


def pareto_front(study: optuna.Study, task: Task) -> list[optuna.trial.FrozenTrial]:
    """The feasible trials no other feasible trial dominates, best first objective first
    (then by trial number); of designs with equal objectives, the first found."""
    signs = [1.0 if DIRECTIONS[name] == "minimize" else -1.0 for name in task.objectives]
    feasible = [t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
                if t.user_attrs.get("failed_stage", "?") is None]
    front, seen = [], set()
    for t in feasible:
        key = tuple(t.values)
        if key in seen or any(_dominates(o.values, t.values, signs) for o in feasible):
            continue
        seen.add(key)
        front.append(t)
    return sorted(front, key=lambda t: (signs[0] * t.values[0], t.number))


def design_text(task: Task, trial: optuna.trial.FrozenTrial) -> str:
    """A design file: a comment saying where it came from, then the design's data."""
    head = (f"# Synthesised by laminate synthesize for task {task.name!r}, trial {trial.number}.\n"
            f"# Objectives: {', '.join(f'{n} = {v!r}' for n, v in zip(task.objectives, trial.values, strict=True))}\n")
    return head + yaml.safe_dump(trial.user_attrs["design"], sort_keys=False, allow_unicode=True)


def write_designs(folder: Path, task: Task, front: list[optuna.trial.FrozenTrial]) -> list[Chosen]:
    (folder / "designs").mkdir(exist_ok=True)
    out = []
    for rank, trial in enumerate(front, start=1):
        rel = f"designs/{rank:02d}_{trial.user_attrs['design']['name']}.yaml"
        (folder / rel).write_text(design_text(task, trial), encoding="utf-8")
        out.append(Chosen(rel, trial))
    return out


def write_pareto_csv(folder: Path, task: Task, chosen: list[Chosen]) -> None:
    with (folder / "pareto.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(["rank", "design", "trial", *task.objectives, *METRICS, "simulate"])
        for rank, c in enumerate(chosen, start=1):
            metrics = c.trial.user_attrs["metrics"]
            command = shlex.join(["laminate", *simulate_command(task, c.file)])
            writer.writerow([rank, c.file, c.trial.number, *(repr(v) for v in c.trial.values),
                             *(repr(metrics.get(m)) for m in METRICS), command])


def write_pareto_png(folder: Path, task: Task, study: optuna.Study, front: list[optuna.trial.FrozenTrial]) -> None:
    trials = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if not trials:
        return
    if len(task.objectives) >= 2:
        points = np.array([t.values[:2] for t in trials], dtype=float)
        labels: list[str] = list(task.objectives[:2])
    else:
        points = np.array([[t.number, t.values[0]] for t in trials], dtype=float)
        labels = ["trial", task.objectives[0]]
    feasible = np.array([t.user_attrs.get("failed_stage", "?") is None for t in trials])
    numbers = {t.number for t in front}
    pareto = np.array([t.number in numbers for t in trials])
    title = f"{task.name}: {len(trials)} trials, {int(feasible.sum())} feasible, {len(front)} non-dominated"
    (folder / "pareto.png").write_bytes(pareto_canvas(points, feasible, pareto, labels, title).png())


def write_chosen(folder: Path, task: Task, chosen: Chosen) -> dict[str, Any]:
    """The chosen design's simulation and workspace in ``chosen/``; its metrics.json payload."""
    from kinematics.jobs.chain_job import run_chain_job
    from kinematics.robot.chain import build_chain
    from kinematics.view.workspace_plot import write_workspace_png
    from laminate.design.spec import load_design
    from laminate.layout.build import build_laminate

    out = folder / "chosen"
    out.mkdir()
    laminate = build_laminate(load_design(folder / chosen.file))
    payload, _ = run_chain_job(laminate, simulation_job(task), out, write_html=False)
    write_workspace_png(laminate, out, build_chain(laminate))
    return payload
