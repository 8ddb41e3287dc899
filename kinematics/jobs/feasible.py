"""What would work instead of a task the robot cannot do: the largest value of the option at fault
(a circle's radius, a step's angle, a sine's amplitude, a periodic task's frequency) that passes
the same feasibility check, found by bisection on it.

The check is the one the task was refused by (:func:`kinematics.jobs.chain_job.make_trajectory`
for a chain, :func:`kinematics.sim.joint_tasks.check_task` for a single joint). It is bisected
between a value that passes (near zero) and the one refused, and the answer rounded down to
:data:`DIGITS` significant digits, so the value it names passes too (what a task asks grows with
each of these options).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from kinematics.jobs.chain_job import ChainJob, make_trajectory
from kinematics.robot.chain import build_chain
from kinematics.sim.design_plant import chain_model
from kinematics.sim.errors import TaskError
from kinematics.sim.joint_tasks import JointTask, Plant, check_task
from laminate.layout.layers.paths import Laminate

# Bisection steps: the bracket shrinks to 2^-14 of the refused value, well under DIGITS' rounding.
BISECTION_STEPS = 14
DIGITS = 3
# The passing end of the bracket, as a fraction of the refused value.
SMALLEST_FRACTION = 1e-3
# The options the search knows, as fields of the task.
SEARCHED = ("radius_mm", "step_angle_deg", "amplitude_deg", "freq_hz")


def round_down(value: float, digits: int = DIGITS) -> float:
    """``value`` rounded toward zero to ``digits`` significant digits."""
    if value == 0.0:
        return 0.0
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(abs(value))))
    return math.copysign(math.floor(abs(value) * scale) / scale, value)


def largest_passing(passes: Callable[[float], bool], refused: float) -> float | None:
    """The largest value in (0, ``refused``] (same sign) for which ``passes`` holds, rounded down;
    None when even :data:`SMALLEST_FRACTION` of it does not pass."""
    lo, hi = SMALLEST_FRACTION * refused, refused
    if not passes(lo):
        return None
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if passes(mid) else (lo, mid)
    best = round_down(lo)
    return best if best != 0.0 and passes(best) else None


def _periodic(job: ChainJob) -> ChainJob:
    """``job`` over the least that shows every sample it asks for: one period of a periodic task
    (every configuration it visits), a moment of a step; the feasibility check looks at all of it."""
    if job.task in ("sine", "circle"):
        return replace(job, duration_s=min(job.duration_s, 1.0 / job.frequency_hz))
    if job.task == "step":
        return replace(job, duration_s=min(job.duration_s, 0.05))
    return job


def chain_alternatives(laminate: Laminate, job: ChainJob, parameter: str | None) -> dict[str, float]:
    """For a chain ``job`` refused on ``parameter``: the largest value of it that passes, and for a
    periodic task also the largest frequency at the asked size; {} when neither can help."""
    model = chain_model(laminate, build_chain(laminate))
    chain = model.chain

    def passes(**change: float) -> bool:
        try:
            make_trajectory(chain, model, _periodic(replace(job, **change)))  # type: ignore[arg-type]
        except TaskError:
            return False
        return True

    out: dict[str, float] = {}
    given = {"radius_mm": job.radius_mm, "step_angle_deg": job.step_angle_deg, "amplitude_deg": job.amplitude_deg}
    if parameter in given and given[parameter] is not None:
        value = largest_passing(lambda x: passes(**{parameter: x}), float(given[parameter]))  # type: ignore[arg-type]
        if value is not None:
            out[parameter] = value
    if job.task in ("sine", "circle") and parameter in ("radius_mm", "amplitude_deg", None):
        value = largest_passing(lambda f: passes(freq_hz=f), job.frequency_hz)
        if value is not None:
            out["freq_hz"] = value
    return out


def joint_alternatives(plant: Plant, task: JointTask, parameter: str | None) -> dict[str, float]:
    """For a single-joint ``task`` refused on ``parameter`` (its step angle or amplitude, deg):
    the largest value that passes :func:`check_task`."""
    field = {"step_angle_deg": "step_angle_rad", "amplitude_deg": "amplitude_rad"}.get(parameter or "")
    if field is None:
        return {}

    def passes(deg: float) -> bool:
        changed = (replace(task, step_angle_rad=math.radians(deg)) if field == "step_angle_rad"
                   else replace(task, amplitude_rad=math.radians(deg)))
        try:
            check_task(plant, changed)
        except TaskError:
            return False
        return True

    value = largest_passing(passes, math.degrees(getattr(task, field)))
    return {} if value is None or parameter is None else {parameter: value}
