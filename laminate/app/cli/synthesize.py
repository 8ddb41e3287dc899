"""``laminate synthesize``: search for designs that do a task, and write them as design files.

The task file is validated like a design (file, field and line; exit 2). The search is
:mod:`laminate.app.synthesis.search` (Optuna on Dask); the outputs are
:mod:`laminate.app.synthesis.outputs` and :mod:`laminate.app.synthesis.report`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from laminate.app.cli.app import app
from laminate.app.cli.options import FORCE_HELP, output_help

if TYPE_CHECKING:  # the command's imports are lazy: start-up time
    import optuna

    from laminate.app.synthesis.task import Task

DEFAULT_TRIALS = 48


class SamplerChoice(str, Enum):
    tpe = "tpe"
    nsga2 = "nsga2"
    random = "random"


@dataclass(frozen=True)
class _TaskIdentity:
    """What the output's manifest names: the task and its file's sha256."""

    name: str
    content_hash: str


@app.command()
def synthesize(
    task_file: Path = typer.Argument(..., metavar="TASK", help="task YAML file"),
    output: Path | None = typer.Option(None, "-o", "--output", metavar="DIR",
                                       help=output_help("synthesis", "out/<task>_synthesis")),
    trials: int = typer.Option(DEFAULT_TRIALS, "--trials", metavar="N",
                               help="trials in all (a resumed study counts those it has)"),
    workers: int | None = typer.Option(None, "--workers", metavar="N",
                                       help="local Dask worker processes (default: one per core)"),
    scheduler: str | None = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                         help="a running Dask scheduler, tcp://HOST:8786, instead of local workers"),
    storage: str | None = typer.Option(None, "--storage", metavar="URL",
                                       help="Optuna storage, e.g. sqlite:///study.db: resumes the task's study "
                                            "(default: a new DIR/study.db)"),
    seed: int = typer.Option(0, "--seed", help="the sampler's seed"),
    sampler: SamplerChoice = typer.Option(SamplerChoice.tpe, "--sampler",
                                          help="TPE or NSGA-II with constraints, or random search (to compare)"),
    force: bool = typer.Option(False, "--force", help=FORCE_HELP),
) -> None:
    """Search designs that reach, hold and track a task's targets; write the best as design files."""
    from laminate.app.cli.common import design_errors, fail
    from laminate.app.synthesis.task import load_task

    if trials < 1:
        raise fail(f"--trials must be 1 or more, got {trials}")
    if workers is not None and scheduler is not None:
        raise fail("--workers and --scheduler: give one (local workers, or a running cluster's scheduler)")
    if workers is not None and workers < 1:
        raise fail(f"--workers must be 1 or more, got {workers}")
    with design_errors():
        task = load_task(task_file)
    if task.family == "gripper":
        raise fail(f"{task_file}: family gripper is not implemented yet (chain and template are)")
    target = output if output is not None else Path("out") / f"{task.name}_synthesis"
    _run(task_file, task, target, force, trials=trials, workers=workers, scheduler=scheduler, storage=storage,
         seed=seed, sampler=sampler.value)


def _run(task_file: Path, task: Task, target: Path, force: bool, *, trials: int, workers: int | None,
         scheduler: str | None, storage: str | None, seed: int, sampler: str) -> None:
    import time

    from rich.markup import escape

    from laminate.app.cli.common import console, design_errors
    from laminate.app.cli.output import output_folder, write_manifest
    from laminate.app.synthesis.outputs import pareto_front, write_chosen, write_designs, write_pareto_csv, write_pareto_png
    from laminate.app.synthesis.report import Settings, report_text

    start = time.perf_counter()
    with output_folder(target, "synthesis", force) as tmp:
        url = storage if storage is not None else f"sqlite:///{tmp / 'study.db'}"
        with design_errors():
            study, ran = _search(task, str(task_file), url, trials, workers, scheduler, seed, sampler)
        front = pareto_front(study, task)
        chosen = write_designs(tmp, task, front)
        write_pareto_csv(tmp, task, chosen)
        write_pareto_png(tmp, task, study, front)
        payload = write_chosen(tmp, task, chosen[0]) if chosen else None
        where = scheduler if scheduler is not None else f"{workers or _cores()} local Dask worker(s)"
        settings = Settings(task_file.name, sampler, seed, trials, where, "DIR/study.db" if storage is None else storage,
                            time.perf_counter() - start, ran)
        (tmp / "report.md").write_text(report_text(task, settings, study, chosen, payload), encoding="utf-8")
        digest = hashlib.sha256(task_file.read_bytes()).hexdigest()
        write_manifest(tmp, "synthesis", _TaskIdentity(task.name, digest), f"laminate synthesize <{task_file.name}>")
    best = f"; best: {chosen[0].file}" if chosen else "; no design met every target"
    console.print(f"{len(front)} non-dominated design(s){escape(best)}", highlight=False)
    console.print(f"[green]wrote[/] {escape(str(target))}", highlight=False)


def _cores() -> int:
    import os

    return os.cpu_count() or 1


def _search(task: Task, task_file: str, url: str, trials: int, workers: int | None, scheduler: str | None,
            seed: int, sampler: str) -> tuple[optuna.Study, int]:
    """Open the study and run it on Dask with a progress bar: trials, feasible share, best so far."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from laminate.app.cli.common import console, fail
    from laminate.app.synthesis.search import Progress as Step
    from laminate.app.synthesis.search import dask_client, open_study, run_search

    try:
        study = open_study(task, url, sampler, seed)  # type: ignore[arg-type]  # a SamplerChoice value
    except (ValueError, ImportError) as err:
        raise fail(f"--storage {url}: {err}") from None
    first = task.objectives[0]
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[note]}"),
               TimeElapsedColumn())
    try:
        with dask_client(workers, scheduler) as client, Progress(*columns, console=console) as bar:
            row = bar.add_task(f"synthesize {task.name}", total=trials, note="")

            def show(step: Step) -> None:
                best = "" if step.best is None else f", best {first} {step.best:.4g}"
                bar.update(row, completed=step.done, note=f"feasible {100 * step.feasible / step.done:.0f} %{best}")

            ran = run_search(study, task, task_file, trials, client, show)
    except OSError as err:
        raise fail(f"--scheduler {scheduler}: cannot reach the Dask scheduler: {err}") from None
    return study, ran
