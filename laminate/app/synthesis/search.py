"""The search: an Optuna study asks for designs, Dask workers score them, the study learns.

The study (multi-objective TPE with constraints, seeded; or NSGA-II, or random search for
comparison) lives in the driver, in Optuna storage: ``sqlite:///study.db`` resumes a study of the
same task name and may be shared. The driver asks for :data:`BATCH` trials at a time, makes each
one's design from its sampled numbers (:mod:`laminate.app.synthesis.families`), sends the designs'
data to the Dask workers (:func:`laminate.app.synthesis.trial.run_trial`, a pure function) and
tells the study the results in trial order. The batch does not depend on the number of workers,
so a seeded search gives the same trials on one worker, two or a cluster.

Each trial's user attributes hold what the outputs need: the design's data, the stage it failed
at, why, every stage's violation (also set as the trial's constraints, which the samplers read),
the simulation's metrics and the seconds it took.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import optuna

from laminate.app.synthesis.families import chain_design, load_template, template_design
from laminate.app.synthesis.task import Task
from laminate.app.synthesis.trial import DIRECTIONS, STAGES, TrialResult, run_trial

if TYPE_CHECKING:
    from distributed import Client

SamplerName = Literal["tpe", "nsga2", "random"]
BATCH = 4
"""Trials asked for at once (and scored in parallel): fixed, so the search is the same on any number of workers."""
STARTUP_TRIALS = 8
"""TPE's random trials before it models the good and bad designs."""
NSGA2_POPULATION = 8


@dataclass(frozen=True)
class Progress:
    """After each batch: trials done of the budget, how many are feasible, the best first objective so far."""

    done: int
    total: int
    feasible: int
    best: float | None


def make_sampler(name: SamplerName, seed: int) -> optuna.samplers.BaseSampler:
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(population_size=NSGA2_POPULATION, seed=seed)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=STARTUP_TRIALS, multivariate=True, constant_liar=True)


def open_study(task: Task, storage: str, sampler: SamplerName, seed: int) -> optuna.Study:
    """The study of ``task`` in ``storage``, created or (same name) resumed. The samplers read each
    trial's constraints (one per stage, :func:`_tell`) from the study."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(study_name=task.name, storage=storage, sampler=make_sampler(sampler, seed),
                               directions=[DIRECTIONS[name] for name in task.objectives], load_if_exists=True)


def design_maker(task: Task, task_file: str) -> Callable[[optuna.trial.Trial], dict[str, Any]]:
    """The task's family as a function of a trial: the design file's data."""
    if task.family == "template":
        template = load_template(task, task_file)
        return lambda trial: template_design(task, template, trial, f"{task.name}_{trial.number:04d}")
    if task.family == "chain":
        return lambda trial: chain_design(task, trial, f"{task.name}_{trial.number:04d}")
    raise NotImplementedError(f"the {task.family} family is not implemented yet")


@contextmanager
def dask_client(workers: int | None, scheduler: str | None) -> Iterator[Client]:
    """A client of the cluster at ``scheduler``, or of a local cluster of ``workers`` processes of
    one thread each (default: one per core), on ports the system picks."""
    import os

    from distributed import Client, LocalCluster

    if scheduler is not None:
        with Client(scheduler) as client:
            yield client
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                      scheduler_port=0, silence_logs=50) as cluster, Client(cluster) as client:
        yield client


def _tell(study: optuna.Study, task: Task, trial: optuna.trial.Trial, data: dict[str, Any], result: TrialResult) -> None:
    for key, value in (("design", data), ("failed_stage", result.failed_stage), ("message", result.message),
                       ("violations", list(result.violations)), ("metrics", result.metrics), ("seconds", result.seconds),
                       ("cpu_s", result.cpu_s)):
        trial.set_user_attr(key, value)
    for stage, violation in zip(STAGES, result.violations, strict=True):
        trial.set_constraint(stage, violation)
    study.tell(trial, [result.objectives[name] for name in task.objectives])


def feasible_trials(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    return [t for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
            if t.user_attrs.get("failed_stage", "?") is None]


def run_search(study: optuna.Study, task: Task, task_file: str, trials: int, client: Client,
               on_batch: Callable[[Progress], None] | None = None) -> int:
    """Run the study up to ``trials`` complete trials in all (a resumed study counts the ones it
    has); return how many this call ran."""
    make = design_maker(task, task_file)
    done = len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))
    ran = 0
    while done < trials:
        batch = [study.ask() for _ in range(min(BATCH, trials - done))]
        designs = [make(trial) for trial in batch]
        futures = client.map(run_trial, [task] * len(designs), designs, pure=False)
        for trial, data, result in zip(batch, designs, client.gather(futures), strict=True):
            _tell(study, task, trial, data, result)
        done, ran = done + len(batch), ran + len(batch)
        if on_batch is not None:
            feasible = feasible_trials(study)
            sign = 1.0 if DIRECTIONS[task.objectives[0]] == "minimize" else -1.0
            best = min((sign * t.values[0] for t in feasible), default=None)
            on_batch(Progress(done, trials, len(feasible), None if best is None else sign * best))
    return ran
