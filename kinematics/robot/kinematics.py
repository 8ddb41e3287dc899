"""Kinematics of a :class:`~kinematics.robot.chain.Chain`: forward kinematics, frame Jacobians, inverse
kinematics to a tip position, and workspace sampling. SI units: q in rad, positions in m, in the
world (fabrication) frame."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from kinematics.robot.chain import Chain

Reference = Literal["world_aligned", "local", "world"]
_REFERENCES = {
    "world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    "local": pin.ReferenceFrame.LOCAL,
    "world": pin.ReferenceFrame.WORLD,
}

# Inverse kinematics defaults. Positions are met to 1 um, three orders below the laser's kerf.
IK_TOLERANCE_M = 1e-6
IK_MAX_ITERATIONS = 200
# Damping of the least-squares step, m: about 1/30 of a typical link (30 mm) lever, so steps stay
# bounded near singular poses (a flat chain is singular for motion in the plane) without slowing
# convergence where the Jacobian is well conditioned.
IK_DAMPING_M = 1e-3
# Largest change of any joint angle in one step, rad: keeps the linearisation honest.
IK_MAX_STEP_RAD = 0.3
# Fresh random starts (seeded) tried after the first start fails: cheap, and they get past the
# local minima that joint limits create.
IK_RESTARTS = 8
# A start is abandoned when this many steps in a row improve the error by less than 0.1 %.
IK_STALL_STEPS = 10


def _check_q(chain: Chain, q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (chain.nq,):
        raise ValueError(f"q must have {chain.nq} joint angles (rad), got {q.shape[0]}")
    return q


def frame_placements(chain: Chain, q: np.ndarray) -> dict[str, pin.SE3]:
    """Every frame's placement in the world at configuration ``q``."""
    q = _check_q(chain, q)
    data = chain.scratch_data()
    pin.framesForwardKinematics(chain.model, data, q)
    return {frame.name: pin.SE3(data.oMf[i]) for i, frame in enumerate(chain.model.frames)}


def frame_placement(chain: Chain, q: np.ndarray, frame: str) -> pin.SE3:
    """One frame's placement in the world at ``q``."""
    q = _check_q(chain, q)
    data = chain.scratch_data()
    pin.framesForwardKinematics(chain.model, data, q)
    return pin.SE3(data.oMf[chain.frame_id(frame)])


def link_placements(chain: Chain, q: np.ndarray) -> dict[str, pin.SE3]:
    """Each link frame's placement in the world at ``q``."""
    q = _check_q(chain, q)
    data = chain.scratch_data()
    pin.framesForwardKinematics(chain.model, data, q)
    return {name: pin.SE3(data.oMf[chain.frame_id(name)]) for name in chain.link_names}


def tip_position(chain: Chain, q: np.ndarray) -> np.ndarray:
    """The end-effector point in the world at ``q``, m."""
    return frame_placement(chain, q, chain.end_effector_frame).translation.copy()


def frame_jacobian(chain: Chain, q: np.ndarray, frame: str, reference: Reference = "world_aligned") -> np.ndarray:
    """The 6 x nq Jacobian (linear rows first, then angular) of ``frame`` at ``q``.

    ``world_aligned``: velocity of the frame origin in world axes (d position / d q);
    ``local``: the frame's own axes; ``world``: spatial velocity at the world origin.
    """
    q = _check_q(chain, q)
    data = chain.scratch_data()
    return _jacobian(chain.model, data, q, chain.frame_id(frame), _REFERENCES[reference])


def _jacobian(model: pin.Model, data: pin.Data, q: np.ndarray, frame_id: int, reference: pin.ReferenceFrame) -> np.ndarray:
    # eigenpy hands a 6 x 1 matrix back as a flat vector: keep it 6 x nv
    return np.array(pin.computeFrameJacobian(model, data, q, frame_id, reference)).reshape(6, model.nv)


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik`. ``success`` is True only if ``error_m <= tolerance_m``."""

    success: bool
    q: np.ndarray
    """best configuration found (within limits), rad"""
    error_m: float
    """distance from the tip at ``q`` to the target, m"""
    iterations: int
    """steps taken over all starts"""
    starts: int
    """starts tried (1 + random restarts used)"""
    tolerance_m: float
    message: str


def solve_ik(
    chain: Chain,
    target_m: np.ndarray,
    q0: np.ndarray | None = None,
    frame: str | None = None,
    tolerance_m: float = IK_TOLERANCE_M,
    max_iterations: int = IK_MAX_ITERATIONS,
    restarts: int = IK_RESTARTS,
    seed: int = 0,
) -> IKResult:
    """Joint angles putting ``frame`` (default: the end effector) at ``target_m``.

    Damped least squares on the position Jacobian, every step clipped to the joint limits, from
    ``q0`` (default: flat) and then from up to ``restarts`` seeded random in-limit starts. Never
    raises for an unreachable target: it returns the closest configuration found with
    ``success=False``.
    """
    target = np.asarray(target_m, dtype=float).reshape(3)
    frame = frame or chain.end_effector_frame
    fid = chain.frame_id(frame)
    model, data = chain.model, chain.scratch_data()
    lower, upper = chain.lower_rad, chain.upper_rad
    rng = np.random.default_rng(seed)
    first = np.clip(_check_q(chain, q0) if q0 is not None else chain.neutral(), lower, upper)
    best_q, best_err = first, np.inf
    total = 0
    tried = 0
    for attempt in range(restarts + 1):
        q = first.copy() if attempt == 0 else rng.uniform(lower, upper)
        tried += 1
        stall = 0
        err = np.inf
        for _ in range(max_iterations):
            pin.framesForwardKinematics(model, data, q)
            e = target - data.oMf[fid].translation
            new_err = float(np.linalg.norm(e))
            if new_err < best_err:
                best_q, best_err = q.copy(), new_err
            if new_err <= tolerance_m:
                return IKResult(True, q.copy(), new_err, total, tried, tolerance_m, "reached")
            stall = stall + 1 if new_err > err * (1.0 - 1e-3) else 0
            if stall >= IK_STALL_STEPS:
                break
            err = new_err
            total += 1
            jac = _jacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            dq = jac.T @ np.linalg.solve(jac @ jac.T + IK_DAMPING_M**2 * np.eye(3), e)
            biggest = float(np.max(np.abs(dq))) if dq.size else 0.0
            if biggest > IK_MAX_STEP_RAD:
                dq *= IK_MAX_STEP_RAD / biggest
            q = np.clip(q + dq, lower, upper)
    return IKResult(
        False, best_q, best_err, total, tried, tolerance_m,
        f"not reached: closest {best_err * 1e3:.3f} mm from the target after {tried} start(s)",
    )


def sample_configurations(chain: Chain, n: int, seed: int = 0) -> np.ndarray:
    """``n`` configurations drawn uniformly within the joint limits (seeded), n x nq, rad."""
    rng = np.random.default_rng(seed)
    return rng.uniform(chain.lower_rad, chain.upper_rad, size=(n, chain.nq))


def sample_workspace(chain: Chain, n: int, seed: int = 0, frame: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Reachable positions of ``frame`` (default: the end effector) at ``n`` seeded in-limit
    configurations: (configurations n x nq rad, positions n x 3 m)."""
    qs = sample_configurations(chain, n, seed)
    fid = chain.frame_id(frame or chain.end_effector_frame)
    data = chain.scratch_data()
    points = np.empty((n, 3))
    for i, q in enumerate(qs):
        pin.framesForwardKinematics(chain.model, data, q)
        points[i] = data.oMf[fid].translation
    return qs, points
