"""One trial of the search: a design's data -> staged checks, cheapest first -> a frozen result.

The stages (:data:`STAGES`) stop at the first failure, and each failure is a constraint violation
with a magnitude (dimensionless, 0 passes) so the sampler learns how far off a design was:

1. ``validation``: the design file's schema and cross-checks (:func:`laminate.design.spec.design_from_data`).
2. ``layout``: the layout (:func:`laminate.layout.build.build_laminate`) and the design rules
   (:func:`laminate.rules.run_rules`): the failed rules' relative shortfalls, summed.
3. ``sheet``: the laminate with its frame on the task's sheet, either way round: mm out / :data:`SHEET_SCALE_MM`.
4. ``joint physics``: each joint's pouch model at its pumps' sustained pressure (what ``laminate check`` reports).
5. ``reach``: every target within the joint limits by inverse kinematics (the least-loaded solution,
   :func:`kinematics.sim.placement.least_loaded_ik`): mm missed beyond the tolerance / :data:`REACH_SCALE_MM`.
6. ``hold``: holding each target with the payload at the tip, the gravity torque (``pin.rnea``
   with no motion) against each pouch pair's torque at the pumps' sustained pressure
   (:meth:`kinematics.sim.placement.ChainStrength.static_load`): the share of the pouch torque
   asked beyond :data:`kinematics.sim.feasibility.FEEDFORWARD_HEADROOM`.
7. ``simulation``: the design's own controller (model-based) tracking the task closed-loop, exactly
   the run ``laminate simulate`` makes with :func:`simulate_command`'s options, nothing written.

Nothing is written to disk and no mesh is made: the robot model is the Pinocchio chain of prisms.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from kinematics.jobs.chain_job import ChainJob, make_trajectory, sim_config
from kinematics.plant.chain_dynamics import gravity_vector
from kinematics.robot.chain import build_chain
from kinematics.sim.chain import simulate_chain
from kinematics.sim.design_plant import ChainModel, chain_model
from kinematics.sim.errors import InfeasiblePath, TaskError
from kinematics.sim.feasibility import FEEDFORWARD_HEADROOM
from kinematics.sim.placement import ChainStrength, least_loaded_ik, working_configuration
from laminate.app.joint_report import joints_report
from laminate.app.synthesis.task import Objective, Task
from laminate.design.errors import DesignError
from laminate.design.spec import Design, design_from_data
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Laminate
from laminate.pneumatics.pumps import sustained_pressures_kpa
from laminate.rules import run_rules

STAGES = ("validation", "layout", "sheet", "joint physics", "reach", "hold", "simulation")
UNREACHED = 1.0
"""The violation of a stage a failed trial never reached: as bad as an unmeasured failure, so a
design that failed later ranks ahead of one that failed earlier."""
UNMEASURED = 1.0
"""The violation of a failure that has no size (a design the layout cannot make)."""
SHEET_SCALE_MM = 10.0
REACH_SCALE_MM = 10.0
SIMULATION_S = 2.0
"""How long a points task is simulated after its 2 s lead-in, s: the tip goes through the points and holds"""
WORST: dict[Objective, float] = {"tracking_mm": 1e3, "torque_margin": -1.0, "area_mm2": 1e6, "joints": float("inf")}
"""Objective values of a design that failed (constrained domination ranks it by its violations)."""
DIRECTIONS: dict[Objective, Literal["minimize", "maximize"]] = {
    "tracking_mm": "minimize", "torque_margin": "maximize", "area_mm2": "minimize", "joints": "minimize",
    "aperture_mm": "maximize", "grip_force_n": "maximize"}


@dataclass(frozen=True)
class TrialResult:
    """What one design scored: the stage it failed at (None: feasible), why, each stage's
    violation, the objectives, the simulation's metrics (``metrics.json``'s) and the time it took."""

    failed_stage: str | None
    message: str
    violations: tuple[float, ...]
    objectives: dict[Objective, float]
    metrics: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    """wall time, s"""
    cpu_s: float = 0.0
    """the worker's CPU time, s (the wall time less the waits of a shared machine)"""

    @property
    def feasible(self) -> bool:
        return self.failed_stage is None


class _Failed(Exception):
    def __init__(self, stage: str, size: float, message: str):
        super().__init__(message)
        self.stage, self.size = stage, size


def simulation_job(task: Task) -> ChainJob:
    """The closed-loop run of the task: a tip circle about the targets' centre when the task has a
    path, else the tip going through the target points and holding the last (model-based control,
    gravity as the task's)."""
    base = ChainJob(task="points", duration_s=SIMULATION_S, gravity_direction=task.gravity_direction)
    if task.targets.path is not None:
        circle = task.targets.path.circle
        c = np.mean(np.array(task.targets.points_mm, dtype=float), axis=0)
        return replace(base, task="circle", radius_mm=circle.radius_mm, freq_hz=circle.freq_hz,
                       centre_mm=(float(c[0]), float(c[1]), float(c[2])), duration_s=1.0 / circle.freq_hz)
    return replace(base, points_mm=task.targets.points_mm)


def simulate_command(task: Task, design_file: str) -> list[str]:
    """The ``laminate simulate`` arguments that rerun a trial's simulation stage."""
    job = simulation_job(task)
    args = ["simulate", design_file, "--task", job.task, "--duration", repr(job.duration_s),
            "--gravity-dir", ",".join(repr(x) for x in job.gravity_direction)]
    if job.task == "circle":
        assert job.centre_mm is not None, "simulation_job gives a circle its centre"
        return args + ["--radius", repr(job.radius_mm), "--freq", repr(job.frequency_hz),
                       "--centre", ",".join(repr(x) for x in job.centre_mm)]
    return args + ["--points", ";".join(",".join(repr(x) for x in p) for p in job.points_mm)]


def _layout(design: Design) -> Laminate:
    try:
        laminate = build_laminate(design)
    except DesignError as err:
        raise _Failed("layout", UNMEASURED, err.problems[0].message) from None
    failed = [r for r in run_rules(laminate) if r.status == "fail"]
    if failed:
        size = sum(abs(r.limit - r.value) / max(abs(r.limit), 1e-9) if r.value is not None and r.limit is not None
                   else UNMEASURED for r in failed)
        raise _Failed("layout", max(size, 1e-3), "; ".join(f"{r.rule}: {r.message}" for r in failed))
    return laminate


def _sheet(laminate: Laminate, task: Task) -> None:
    x0, y0, x1, y1 = laminate.sheet.bounds
    w, h = x1 - x0, y1 - y0
    sw, sh = task.sheet_mm
    out = min(max(w - sw, 0.0) + max(h - sh, 0.0), max(w - sh, 0.0) + max(h - sw, 0.0))
    if out > 0.0:
        raise _Failed("sheet", out / SHEET_SCALE_MM, f"the laminate's sheet is {w:.1f} x {h:.1f} mm, "
                      f"{out:.1f} mm more than the {sw:g} x {sh:g} mm sheet")


def _physics(design: Design) -> None:
    try:
        joints_report(design, sustained_pressures_kpa(design))
    except DesignError as err:
        raise _Failed("joint physics", UNMEASURED, err.problems[0].message) from None


def with_payload(strength: ChainStrength, frame_id: int, payload_kg: float) -> ChainStrength:
    """``strength`` with a point mass of ``payload_kg`` at the frame ``frame_id`` (the tip)."""
    model = strength.model.copy()
    frame = model.frames[frame_id]
    model.inertias[frame.parentJoint] += pin.Inertia(payload_kg, frame.placement.translation, np.zeros((3, 3)))
    return ChainStrength(model, strength.actuators, strength.p_max_psi)


def _reach_and_hold(model: ChainModel, task: Task) -> float:
    """Stages reach and hold; the torque margin (1 - the largest share of any joint's pouch torque
    that holding any target with the payload takes)."""
    chain = model.chain
    strength = model.strength(gravity_vector(True, task.gravity_direction))
    q_work = working_configuration(chain, strength)
    tol_m = task.targets.tolerance_mm * 1e-3
    found = [least_loaded_ik(chain, np.asarray(p) * 1e-3, q_work, strength, tol_m) for p in task.targets.points_mm]
    missed = [max(r.error_m * 1e3 - task.targets.tolerance_mm, 0.0) for r in found]
    if any(missed):
        worst = int(np.argmax(missed))
        raise _Failed("reach", sum(missed) / REACH_SCALE_MM,
                      f"target {worst + 1} is missed by {found[worst].error_m * 1e3:.2f} mm within the joint limits")
    loaded = with_payload(strength, chain.frame_id(chain.end_effector_frame), task.payload_kg)
    ratios = [float(np.max(np.abs(loaded.static_load_ratio(r.q)))) for r in found]
    worst = int(np.argmax(ratios))
    if ratios[worst] > FEEDFORWARD_HEADROOM:
        raise _Failed("hold", ratios[worst] - FEEDFORWARD_HEADROOM,
                      f"holding target {worst + 1} with {task.payload_g:g} g takes {100 * ratios[worst]:.0f} % of a joint's "
                      f"pouch torque at the sustained pressure (at most {100 * FEEDFORWARD_HEADROOM:.0f} %)")
    return 1.0 - ratios[worst]


def _simulate(model: ChainModel, task: Task) -> dict[str, Any]:
    job = simulation_job(task)
    try:
        trajectory = make_trajectory(model.chain, model, job)
    except InfeasiblePath as err:
        short = abs(err.needed_nm) / max(abs(err.available_nm), 1e-12) - FEEDFORWARD_HEADROOM
        raise _Failed("simulation", max(short, 1e-3), str(err)) from None
    except TaskError as err:
        raise _Failed("simulation", UNMEASURED / 2, str(err)) from None
    return simulate_chain(model, trajectory, sim_config(job)).metrics()


def _stages(task: Task, data: dict[str, Any], scores: dict[Objective, float]) -> dict[str, Any]:
    try:
        design = design_from_data(data, f"{data.get('name')}.yaml")
    except DesignError as err:
        raise _Failed("validation", UNMEASURED, err.problems[0].render(err.file)) from None
    scores["joints"] = float(len(design.joints))
    laminate = _layout(design)
    scores["area_mm2"] = float(laminate.linkage.outline.area)
    _sheet(laminate, task)
    _physics(design)
    model = chain_model(laminate, build_chain(laminate))
    scores["torque_margin"] = _reach_and_hold(model, task)
    metrics = _simulate(model, task)
    scores["tracking_mm"] = float(metrics["rms_tip_error_mm"])
    return metrics


def run_trial(task: Task, data: dict[str, Any]) -> TrialResult:
    """Score the design ``data`` on ``task`` (a pure function of both: the simulation is seeded)."""
    start, cpu = time.perf_counter(), time.process_time()
    scores: dict[Objective, float] = {}
    try:
        metrics = _stages(task, data, scores)
    except _Failed as failure:
        index = STAGES.index(failure.stage)
        violations = tuple([0.0] * index + [failure.size] + [UNREACHED] * (len(STAGES) - index - 1))
        objectives = {name: scores.get(name, WORST[name]) for name in task.objectives}
        return TrialResult(failure.stage, str(failure), violations, objectives, seconds=time.perf_counter() - start,
                           cpu_s=time.process_time() - cpu)
    objectives = {name: scores[name] for name in task.objectives}
    return TrialResult(None, "", (0.0,) * len(STAGES), objectives, metrics, time.perf_counter() - start,
                       time.process_time() - cpu)
