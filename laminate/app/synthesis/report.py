"""``report.md``: the task, the search's settings, the trials (time per trial, failures by stage),
the non-dominated designs and the chosen one's key numbers and pictures. The times are measured,
so this file differs between two runs of the same seeded search; the designs, ``pareto.csv``,
``pareto.png`` and ``chosen/`` do not."""

from __future__ import annotations

import shlex
import statistics
from collections import Counter
from dataclasses import dataclass
from typing import Any

import optuna

from laminate.app.synthesis.outputs import Chosen
from laminate.app.synthesis.search import BATCH
from laminate.app.synthesis.task import Task
from laminate.app.synthesis.trial import STAGES, simulate_command


@dataclass(frozen=True)
class Settings:
    """How the search ran."""

    task_file: str
    sampler: str
    seed: int
    trials: int
    workers: str
    """"2 local workers" or the scheduler's address"""
    storage: str
    wall_s: float
    ran: int
    """trials this run scored (the rest were in the resumed study)"""


def _task_lines(task: Task, settings: Settings) -> list[str]:
    t = task.targets
    path = f"; then a tip circle of {t.path.circle.radius_mm:g} mm at {t.path.circle.freq_hz:g} Hz" if t.path else ""
    return [f"# laminate synthesize: {task.name}", "",
            f"- task file: `{settings.task_file}`; family {task.family}, joints {task.joints}, "
            f"sheet {task.sheet_mm[0]:g} x {task.sheet_mm[1]:g} mm",
            f"- gravity along {list(task.gravity_direction)}, payload {task.payload_g:g} g at the tip",
            f"- targets (mm): {[list(p) for p in t.points_mm]} within {t.tolerance_mm:g} mm{path}",
            f"- objectives: {', '.join(task.objectives)}", "",
            "## Settings", "",
            f"- sampler {settings.sampler}, seed {settings.seed}, {BATCH} trials per batch; {settings.workers}",
            f"- storage `{settings.storage}` (study {task.name!r}), budget {settings.trials} trials, "
            f"{settings.ran} scored by this run", ""]


def _trial_lines(study: optuna.Study, settings: Settings) -> list[str]:
    trials = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    seconds = [float(t.user_attrs.get("seconds", 0.0)) for t in trials]
    cpu = [float(t.user_attrs.get("cpu_s", 0.0)) for t in trials]
    stages = Counter(t.user_attrs.get("failed_stage") for t in trials)
    n = max(len(trials), 1)
    out = ["## Trials", "",
           f"- {len(trials)} trials, {stages[None]} feasible ({100 * stages[None] / n:.0f} %)",
           f"- wall time {settings.wall_s:.1f} s for {settings.ran} trials "
           f"({settings.ran / max(settings.wall_s, 1e-9):.2f} trials/s, cluster start-up included)",
           f"- time per trial on a worker: mean {statistics.fmean(seconds or [0.0]):.2f} s, "
           f"median {statistics.median(seconds or [0.0]):.2f} s, longest {max(seconds or [0.0]):.2f} s; "
           f"CPU mean {statistics.fmean(cpu or [0.0]):.2f} s (load average {_load()})", "",
           "| stage failed | trials | share |", "| --- | ---: | ---: |"]
    out += [f"| {stage} | {stages[stage]} | {100 * stages[stage] / n:.0f} % |" for stage in STAGES if stages[stage]]
    return out + [f"| (none: feasible) | {stages[None]} | {100 * stages[None] / n:.0f} % |", ""]


def _load() -> str:
    import os

    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "unknown"


def _front_lines(task: Task, chosen: list[Chosen]) -> list[str]:
    out = ["## Non-dominated designs", ""]
    if not chosen:
        return out + ["No design met every target: see the failures above; a larger budget or a wider task may.", ""]
    out += ["| design | trial | " + " | ".join(task.objectives) + " |", "| --- | ---: |" + " ---: |" * len(task.objectives)]
    out += [f"| `{c.file}` | {c.trial.number} | " + " | ".join(f"{v:.4g}" for v in c.trial.values) + " |" for c in chosen]
    return out + [""]


def _chosen_lines(task: Task, chosen: Chosen, payload: dict[str, Any]) -> list[str]:
    design = chosen.trial.user_attrs["design"]
    chain = design["linkage"].get("chain")
    metrics = payload["metrics"]
    out = [f"## Chosen design: `{chosen.file}`", ""]
    if chain is not None:
        lengths = ", ".join(f"{link['length_mm']:g}" for link in chain["links"])
        out.append(f"- {len(chain['links'])} joints; base {chain['base']['length_mm']:g} x {chain['base']['width_mm']:g} mm, "
                   f"links {lengths} mm long")
    out += [f"- {name}: {value:.4g}" for name, value in zip(task.objectives, chosen.trial.values, strict=True)]
    out += [f"- simulation ({payload['controller']}, {payload['task']}): RMS tip error {metrics['rms_tip_error_mm']:.4g} mm, "
            f"largest {metrics['max_tip_error_mm']:.4g} mm, RMS joint error {metrics['rms_angle_error_rad']:.4g} rad",
            "- reproduce: `" + shlex.join(["laminate", *simulate_command(task, chosen.file)]) + "`", "",
            "![workspace](chosen/workspace.png)", "", "![tip path](chosen/tip.png)", "", "![joints](chosen/joints.png)", "",
            "![pareto](pareto.png)", ""]
    return out


def report_text(task: Task, settings: Settings, study: optuna.Study, chosen: list[Chosen],
                payload: dict[str, Any] | None) -> str:
    lines = _task_lines(task, settings) + _trial_lines(study, settings) + _front_lines(task, chosen)
    if chosen and payload is not None:
        lines += _chosen_lines(task, chosen[0], payload)
    return "\n".join(lines)
