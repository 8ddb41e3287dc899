"""Desired motions of a whole chain, sampled at the control rate.

Joint-space tasks (per-joint steps and sines, via-point paths) give the angles directly; tip
tasks (a circle, a line, a list of points) are turned into joint angles by the chain's inverse
kinematics within the joint limits, solved on a coarser grid warm-started from the previous
sample and interpolated to the control rate. A tip point the chain cannot reach is an error that
says when and where, not a silently distorted path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from kinematics.robot.chain import Chain
from kinematics.robot.inertia import M_PER_MM
from kinematics.robot.kinematics import frame_jacobian, tip_position
from kinematics.sim.errors import InfeasiblePath, TaskError
from kinematics.sim.feasibility import FEEDFORWARD_HEADROOM, check_feasible, load_ratio, path_demand
from kinematics.sim.placement import ChainStrength, least_loaded_ik, path_ik, reach_m, working_configuration

# Inverse kinematics runs at this rate along a tip path; cubic splines fill in the control rate.
IK_RATE_HZ = 100.0
# A tip path may miss its target by this much before the task is refused, m.
IK_PATH_TOLERANCE_M = 1e-5
# Tip tasks start with this lead-in, s: the joints move from flat to the path's first point by a
# minimum-jerk blend and hold it, so the path is not started with a step the pumps cannot follow.
DEFAULT_SETTLE_S = 2.0
# Fraction of the tip's reach (distance from the first joint) used as the default circle radius.
DEFAULT_CIRCLE_RADIUS_FRACTION = 0.08


@dataclass(frozen=True)
class Placement:
    """Where a tip task was put and why: its centre or start (m), the working configuration (rad),
    the circle's radius (m), the largest share of any joint's pouch torque it takes."""

    centre_m: np.ndarray
    q_work_rad: np.ndarray
    radius_m: float | None
    peak_load_ratio: float | None
    reason: str


@dataclass(frozen=True)
class ChainTrajectory:
    """Desired joint angles (rad) and stiffnesses (N m/rad) at each control instant (s)."""

    t_s: np.ndarray
    q_rad: np.ndarray
    """T x n"""
    k_nm_per_rad: np.ndarray
    """T x n"""
    tip_m: np.ndarray | None
    """T x 3 desired tip path for tip tasks, else None"""
    label: str
    settle_s: float = 0.0
    """lead-in from the flat laminate to the task's start; metrics count only after it"""
    placement: Placement | None = None
    """where a tip task was put, and why"""

    @property
    def tracking(self) -> np.ndarray:
        """Mask of the instants after the lead-in."""
        return self.t_s >= self.settle_s - 1e-12


def time_grid(duration_s: float, dt_s: float) -> np.ndarray:
    if duration_s <= 0 or dt_s <= 0:
        raise TaskError("the duration and time step must be positive", "duration_s", duration_s, 0.0)
    return np.arange(round(duration_s / dt_s) + 1) * dt_s


def _constant_k(t: np.ndarray, k: np.ndarray) -> np.ndarray:
    return np.broadcast_to(np.asarray(k, dtype=float), (t.size, k.size)).copy()


def _check_within_limits(chain: Chain, lowest: np.ndarray, highest: np.ndarray, what: str, parameter: str) -> None:
    """Refuse joint targets outside the joint limits (rad), naming the first joint concerned and
    the task ``parameter`` at fault."""
    outside = (np.asarray(lowest) < chain.lower_rad - 1e-12) | (np.asarray(highest) > chain.upper_rad + 1e-12)
    if outside.any():
        i = int(np.argmax(outside))
        lo = math.degrees(float(np.broadcast_to(lowest, outside.shape)[i]))
        hi = math.degrees(float(np.broadcast_to(highest, outside.shape)[i]))
        span = f"{lo:.1f} deg" if lo == hi else f"[{lo:.1f}, {hi:.1f}] deg"
        limits = (math.degrees(chain.lower_rad[i]), math.degrees(chain.upper_rad[i]))
        raise TaskError(f"{what}: joint {chain.joint_names[i]!r} would go to {span}, outside its limits "
                        f"[{limits[0]:.1f}, {limits[1]:.1f}] deg", parameter, (lo, hi), limits)


def step_task(chain: Chain, duration_s: float, dt_s: float, amplitude_rad: np.ndarray, k: np.ndarray) -> ChainTrajectory:
    """Every joint steps from flat to its own ``amplitude_rad`` at t = 0."""
    t = time_grid(duration_s, dt_s)
    amplitude = np.broadcast_to(np.asarray(amplitude_rad, dtype=float), (chain.nq,))
    _check_within_limits(chain, amplitude, amplitude, "the step", "step_angle_deg")
    q = np.broadcast_to(amplitude, (t.size, chain.nq)).copy()
    return ChainTrajectory(t, q, _constant_k(t, k), None, "step")


def sine_task(chain: Chain, duration_s: float, dt_s: float, amplitude_rad: np.ndarray, freq_hz: float, k: np.ndarray,
              settle_s: float = DEFAULT_SETTLE_S) -> ChainTrajectory:
    """q_i = A_i sin(2 pi f t + i pi / n): the joints out of phase so the tip traces a loop, for
    ``duration_s`` after a lead-in of ``settle_s`` from flat to the sines' first values."""
    t = time_grid(duration_s, dt_s)
    n = chain.nq
    amplitude = np.abs(np.broadcast_to(np.asarray(amplitude_rad, dtype=float), (n,)))
    _check_within_limits(chain, -amplitude, amplitude, "the sine", "amplitude_deg")
    phase = np.arange(n) * math.pi / max(n, 1)
    sines = lambda times: np.asarray(amplitude_rad) * np.sin(2 * math.pi * freq_hz * times[:, None] + phase[None, :])  # noqa: E731
    q_all, t_all, lead = _with_lead_in(sines(t), dt_s, settle_s, sines(_lead_times(dt_s, settle_s) - settle_s))
    return ChainTrajectory(t_all, q_all, _constant_k(t_all, k), None, f"sine {freq_hz:g} Hz", lead)


def _lead_times(dt_s: float, settle_s: float) -> np.ndarray:
    """The instants of a lead-in of ``settle_s`` (the whole lead-in, however short the task), s."""
    return np.arange(round(settle_s / dt_s)) * dt_s


def _with_lead_in(q_path: np.ndarray, dt_s: float, settle_s: float,
                  q_before: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """``q_path`` (T x n) after a lead-in of ``settle_s`` from flat: a minimum-jerk blend, over
    its first three quarters, from flat onto ``q_before`` (the path continued back over the lead-in,
    so a periodic path is joined at its own speed) or else onto the path's first sample.
    (angles, times, lead-in s)."""
    lead = _lead_times(dt_s, settle_s)
    blend = _min_jerk(lead / (0.75 * settle_s))[:, None] if lead.size else np.zeros((0, 1))
    target = q_before if q_before is not None else q_path[:1]
    q = np.vstack([blend * target, q_path])
    return q, np.arange(q.shape[0]) * dt_s, float(lead.size * dt_s)


def via_task(chain: Chain, duration_s: float, dt_s: float, via_rad: np.ndarray, k: np.ndarray) -> ChainTrajectory:
    """A smooth (monotone cubic) joint path through via points spread evenly over the duration,
    starting from flat."""
    via = np.atleast_2d(np.asarray(via_rad, dtype=float))
    if via.shape[1] != chain.nq:
        raise TaskError(f"each via point needs {chain.nq} joint angles, got {via.shape[1]}", "via_deg", via.shape[1], chain.nq)
    for row, point in enumerate(via, start=1):
        _check_within_limits(chain, point, point, f"via point {row}", "via_deg")
    points = np.vstack([chain.neutral(), via])
    t = time_grid(duration_s, dt_s)
    knots = np.linspace(0.0, t[-1], len(points))
    from scipy.interpolate import PchipInterpolator  # with scipy.optimize, 0.3 s: only via points pay it

    q = PchipInterpolator(knots, points, axis=0)(t)
    return ChainTrajectory(t, q, _constant_k(t, k), None, f"via {len(via)} point(s)")


def circle_plane(chain: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal directions in which the tip moves most easily at ``q`` (the leading left
    singular vectors of its position Jacobian)."""
    jac = frame_jacobian(chain, q, chain.end_effector_frame)[:3]
    u, _, _ = np.linalg.svd(jac)
    return u[:, 0], u[:, 1]


def circle_path(centre_m: np.ndarray, e1: np.ndarray, e2: np.ndarray, t: np.ndarray, radius_m: float,
                freq_hz: float) -> np.ndarray:
    """Tip positions (T x 3, m) on a circle about ``centre_m`` in the plane of ``e1``, ``e2``."""
    angle = 2 * math.pi * freq_hz * t
    return centre_m[None, :] + radius_m * (np.cos(angle)[:, None] * e1[None, :] + np.sin(angle)[:, None] * e2[None, :])


def points_path(t: np.ndarray, points_m: np.ndarray) -> np.ndarray:
    """Tip positions (T x 3, m) along straight segments through ``points_m`` with minimum-jerk
    timing on each, the segments sharing the duration by length."""
    pts = np.atleast_2d(np.asarray(points_m, dtype=float))
    if pts.shape[0] < 2:
        raise TaskError("a tip path needs at least two points", "points_mm")
    lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if lengths.sum() == 0:
        raise TaskError("the tip path's points are all the same", "points_mm")
    bounds = np.concatenate([[0.0], np.cumsum(lengths) / lengths.sum()]) * t[-1]
    out = np.empty((t.size, 3))
    for i in range(len(lengths)):
        inside = (t >= bounds[i]) & (t <= bounds[i + 1])
        span = max(bounds[i + 1] - bounds[i], 1e-12)
        s = (t[inside] - bounds[i]) / span
        out[inside] = pts[i] + _min_jerk(s)[:, None] * (pts[i + 1] - pts[i])
    return out


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _mm(p: np.ndarray) -> str:
    return "({:.2f}, {:.2f}, {:.2f}) mm".format(*(np.asarray(p) / M_PER_MM))


def tip_task(chain: Chain, t: np.ndarray, tip_m: np.ndarray, k: np.ndarray, label: str, q_rest: np.ndarray,
             settle_s: float = DEFAULT_SETTLE_S, parameter: str | None = None,
             tip_before_m: np.ndarray | None = None) -> ChainTrajectory:
    """Joint trajectory that puts the tip on ``tip_m`` (T x 3, m) at every control instant after a
    lead-in of ``settle_s`` from the flat laminate (the path is shifted to start then); inverse
    kinematics by :func:`kinematics.sim.placement.path_ik`, drawn toward ``q_rest``.
    ``tip_before_m``: the path continued back over the lead-in, which a periodic path is joined
    from at its own speed (else the lead-in stops on the path's first point)."""
    dt = t[1] - t[0] if t.size > 1 else 1.0
    before = 0 if tip_before_m is None else len(tip_before_m)
    if before and tip_before_m is not None:
        t = np.concatenate([_lead_times(dt, settle_s) - settle_s, t])
        tip_m = np.vstack([tip_before_m, tip_m])
    stride = max(1, round(1.0 / (IK_RATE_HZ * dt)))
    index = np.unique(np.concatenate([np.arange(0, t.size, stride), [t.size - 1]]))
    solved, miss = path_ik(chain, tip_m[index], q_rest, IK_PATH_TOLERANCE_M)
    bad = np.nonzero(miss > IK_PATH_TOLERANCE_M)[0]
    if bad.size:
        row = int(bad[0])
        i = int(index[row])
        raise TaskError(f"the tip path leaves the workspace at t = {t[i] + settle_s:.3f} s: the tip misses "
                        f"{_mm(tip_m[i])} by {miss[row] / M_PER_MM:.3f} mm within the joint limits",
                        parameter, float(miss[row]), IK_PATH_TOLERANCE_M, i - before)
    from scipy.interpolate import CubicSpline  # with scipy.optimize, 0.3 s: only a tip path pays it

    q_path = CubicSpline(t[index], solved, axis=0)(t) if index.size > 3 else np.repeat(solved[:1], t.size, axis=0)
    q, t_all, lead = _with_lead_in(q_path[before:], dt, settle_s, q_path[:before] if before else None)
    tips = np.vstack([np.full((q.shape[0] - t.size + before, 3), np.nan), tip_m[before:]])
    q = np.clip(q, chain.lower_rad, chain.upper_rad)  # spline overshoot of a sample on a limit
    return ChainTrajectory(t_all, q, _constant_k(t_all, k), tips, label, lead)


def _demand_check(trajectory: ChainTrajectory, strength: ChainStrength, chain: Chain, parameter: str | None,
                  headroom: float = FEEDFORWARD_HEADROOM) -> float:
    """Refuse (raise) a trajectory whose tracking window the pouches cannot hold (with
    ``headroom``); else the largest share of any joint's torque it takes."""
    dt = float(trajectory.t_s[1] - trajectory.t_s[0])
    demand = path_demand(strength.model, strength.actuators, trajectory.q_rad, trajectory.k_nm_per_rad, dt)
    window = trajectory.tracking
    check_feasible(chain, strength.actuators, demand, trajectory.t_s, strength.p_max_psi, window, parameter, headroom)
    ratio = load_ratio(strength.actuators, trajectory.q_rad[window], demand.spring_nm[window], strength.p_max_psi)
    return float(ratio.max())


# A default circle that leaves the workspace, or asks more than the pouches give, is shrunk by
# half this many times before giving up.
CIRCLE_SHRINK_TRIES = 4
# The default circle takes at most this share of any joint's pouch torque: holding a torque near
# the pumps' ceiling leaves them no voltage to move with (at 2.4 psi the pump runs at 12 V), and
# the feedback needs room on top of the plan.
DEFAULT_CIRCLE_HEADROOM = 0.5


def circle_task(chain: Chain, duration_s: float, dt_s: float, radius_m: float | None, freq_hz: float, k: np.ndarray,
                strength: ChainStrength | None = None, centre_m: np.ndarray | None = None) -> ChainTrajectory:
    """``duration_s`` of tip circles after the lead-in, about the tip at the working configuration
    (:func:`kinematics.sim.placement.working_configuration`: least gravity load, mid-range joints,
    the tip free to move two ways) in the plane of the tip's two easiest directions there. With no
    radius given, :data:`DEFAULT_CIRCLE_RADIUS_FRACTION` of the reach, halved until the circle
    lies in the workspace and the pouches can hold it (with ``strength``). ``centre_m``: about this
    point instead, the joints there by the least-loaded inverse kinematics from the working configuration."""
    t = time_grid(duration_s, dt_s)
    q_work = working_configuration(chain, strength)
    if centre_m is not None:
        best = least_loaded_ik(chain, np.asarray(centre_m, dtype=float), q_work, strength, IK_PATH_TOLERANCE_M)
        if not best.success:
            raise TaskError(f"the circle's centre {_mm(centre_m)} is out of reach within the joint limits: the closest the "
                            f"tip gets is {best.error_m / M_PER_MM:.3f} mm away", "centre_mm", None, float(best.error_m))
        q_work = best.q
    jac = frame_jacobian(chain, q_work, chain.end_effector_frame)[:3]
    singular = np.linalg.svd(jac, compute_uv=False)
    if singular.size < 2 or singular[1] < 1e-6 * max(singular[0], 1e-12):
        raise TaskError("the tip can move in only one direction here, so it cannot trace a circle: a circle needs at "
                        "least two joints whose axes move the tip in different directions; use a joint task (step or sine)",
                        "task", "circle")
    centre = tip_position(chain, q_work)
    e1, e2 = circle_plane(chain, q_work)
    radius = radius_m if radius_m is not None else DEFAULT_CIRCLE_RADIUS_FRACTION * reach_m(chain)
    last: TaskError | None = None
    for attempt in range(CIRCLE_SHRINK_TRIES + 1 if radius_m is None else 1):
        try:
            label = f"tip circle {radius / M_PER_MM:.2f} mm, {freq_hz:g} Hz"
            lead = _lead_times(dt_s, DEFAULT_SETTLE_S) - DEFAULT_SETTLE_S
            traj = tip_task(chain, t, circle_path(centre, e1, e2, t, radius, freq_hz), k, label, q_work,
                            parameter="radius_mm", tip_before_m=circle_path(centre, e1, e2, lead, radius, freq_hz))
            # a circle of our choosing keeps the pumps clear of their ceiling; one asked for need
            # only be possible
            headroom = DEFAULT_CIRCLE_HEADROOM if radius_m is None else FEEDFORWARD_HEADROOM
            peak = _demand_check(traj, strength, chain, "radius_mm", headroom) if strength is not None else None
        except TaskError as err:
            if radius_m is not None:
                raise
            last = err
            radius /= 2.0
            continue
        why = (f"centred at {_mm(centre)}, where the joints sit at "
               f"{', '.join(f'{math.degrees(a):.0f}' for a in q_work)} deg: " +
               ("the point asked for, reached by the joint angles that load the pouches least" if centre_m is not None else
                "the configuration of least gravity load with mid-range joints and the tip free to move two ways"))
        if peak is not None:
            why += f"; the circle takes at most {100 * peak:.0f} % of any joint's pouch torque"
        if radius_m is None:
            why += (f"; radius {DEFAULT_CIRCLE_RADIUS_FRACTION * 100:.0f} % of the reach" +
                    (f", halved {attempt} time(s) to stay feasible" if attempt else ""))
        return replace(traj, placement=Placement(centre, q_work, radius, peak, why))
    assert last is not None
    note = (f"; even a circle of radius {radius * 2 / M_PER_MM:.2f} mm about the configuration of least gravity load "
            "is more than this design can do")
    if isinstance(last, InfeasiblePath):
        raise InfeasiblePath(None, last.joint, last.t_s, last.angle_rad, last.needed_nm, last.available_nm,
                             last.p_max_psi, last.index, note)
    raise TaskError(f"{last}{note}", "task", "circle", None, last.index)


def points_task(chain: Chain, duration_s: float, dt_s: float, points_m: np.ndarray, k: np.ndarray,
                strength: ChainStrength | None = None) -> ChainTrajectory:
    """A tip path through ``points_m`` over ``duration_s`` after the lead-in, which brings the tip
    to the first point (one point: go there and hold it). Inverse kinematics starts from the
    working configuration; a point out of reach is refused with the closest the tip gets to it."""
    t = time_grid(duration_s, dt_s)
    q_work = working_configuration(chain, strength)
    pts = np.atleast_2d(np.asarray(points_m, dtype=float))
    first = None
    for number, point in enumerate(pts, start=1):
        best = least_loaded_ik(chain, point, q_work, strength, IK_PATH_TOLERANCE_M)
        if not best.success:
            raise TaskError(f"point {number}, {_mm(point)}, is out of reach within the joint limits: the closest the tip "
                            f"gets is {best.error_m / M_PER_MM:.3f} mm away, at {_mm(tip_position(chain, best.q))}",
                            "points_mm", tuple(float(x / M_PER_MM) for x in point), float(best.error_m / M_PER_MM))
        first = best.q if first is None else first
    assert first is not None, "np.atleast_2d gives at least one point"
    path = points_path(t, pts) if len(pts) > 1 else np.repeat(pts, t.size, axis=0)
    traj = tip_task(chain, t, path, k, f"tip path through {len(pts)} point(s)", first, parameter="points_mm")
    peak = _demand_check(traj, strength, chain, "points_mm") if strength is not None else None
    return replace(traj, placement=Placement(pts[0], first, None, peak, f"starts at point 1, {_mm(pts[0])}, reached from "
                                             "the working configuration by the joint angles that load the pouches least"))
