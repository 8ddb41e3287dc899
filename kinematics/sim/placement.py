"""Where a chain works best: the configuration tip tasks are placed about, and inverse kinematics
along a tip path that keeps a redundant chain near it.

The working configuration minimises, within the joint limits (less :data:`LIMIT_MARGIN_FRACTION`
of each range),

    sum_i [r_i^2 + W_OVERLOAD max(r_i - SAFE_LOAD_RATIO, 0)^2]  +  W_MID sum_i ((q_i - mid_i) / half_range_i)^2
        -  W_MOBILITY log(s_2(q) / reach)

with ``r_i`` the share of joint i's pouch torque that holding the chain still takes at ``q``
(:func:`kinematics.sim.feasibility.load_ratio`: the least gravity load), plus the overload
penalty wherever a joint must lift against its load on the way there from flat (a place the arm
can be brought to), the mid-range term
keeping every joint room both ways, and ``s_2`` the second singular value of the tip's position
Jacobian, which a tip circle needs (a flat laminate moves its tip in one direction only). Path
inverse kinematics: damped least squares on the position Jacobian, warm-started from the previous
sample, plus the null-space step ``(I - J^+ J) GAIN (q_rest - q)`` toward the working
configuration, so a redundant chain's joint path is smooth and stays where the load is least.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinematics.plant.chain_dynamics import ChainActuators
from kinematics.robot.chain import Chain
from kinematics.robot.kinematics import IK_DAMPING_M, IK_MAX_STEP_RAD, IKResult, frame_jacobian, solve_ik, tip_position
from kinematics.sim.feasibility import load_ratio

# The working configuration keeps this fraction of each joint's range clear of either limit.
LIMIT_MARGIN_FRACTION = 0.1
# Weights of the working configuration's cost (see the module docstring): the gravity load counts
# most; mid-range and mobility break its ties and keep the tip able to move both ways.
W_MID = 0.1
W_MOBILITY = 0.2
# A joint loaded past this share of its pouch torque is penalised this much harder: the task on top
# of holding still needs the rest.
SAFE_LOAD_RATIO = 0.4
W_OVERLOAD = 100.0
# The gravity load counts at these fractions of the way from the flat laminate (where every task
# starts) to the configuration where the joint lifts against it: a configuration only reachable by
# lifting through one the pouches cannot hold is no place to work (a joint may let the load carry
# it down through one).
LEAD_IN_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
# Null-space pull toward the working configuration per iteration (fraction of the gap).
NULL_SPACE_GAIN = 0.2
PATH_IK_ITERATIONS = 50


@dataclass(frozen=True)
class ChainStrength:
    """What a chain's pouches can do against its own weight: the model with gravity, the pouch
    maps and each joint's pumps' largest sustained pressure (psi)."""

    model: pin.Model
    actuators: ChainActuators
    p_max_psi: np.ndarray

    def static_load(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per joint, (the share of its pouch torque that holding still at ``q_rad`` takes, the
        torque its springs must exert there N m)."""
        data = self.model.createData()
        tau = pin.computeGeneralizedGravity(self.model, data, q_rad) + self.actuators.passive_k_nm_per_rad * q_rad
        return load_ratio(self.actuators, q_rad, tau, self.p_max_psi), tau

    def static_load_ratio(self, q_rad: np.ndarray) -> np.ndarray:
        """Per joint, the share of its pouch torque that holding still at ``q_rad`` takes."""
        return self.static_load(q_rad)[0]


def reach_m(chain: Chain) -> float:
    """Distance from the first joint to the tip at rest, m."""
    first = np.asarray(chain.joints[0].origin_m)
    return float(np.linalg.norm(tip_position(chain, chain.neutral()) - first))


def working_configuration(chain: Chain, strength: ChainStrength | None, seeds: tuple[np.ndarray, ...] = ()) -> np.ndarray:
    """The configuration of the module docstring, rad (gravity load ignored without ``strength``)."""
    span = chain.upper_rad - chain.lower_rad
    lower = chain.lower_rad + LIMIT_MARGIN_FRACTION * span
    upper = chain.upper_rad - LIMIT_MARGIN_FRACTION * span
    mid, half = 0.5 * (chain.upper_rad + chain.lower_rad), 0.5 * span
    reach = reach_m(chain)

    def cost(q: np.ndarray) -> float:
        jac = frame_jacobian(chain, q, chain.end_effector_frame)[:3]
        singular = np.linalg.svd(jac, compute_uv=False)
        mobility = np.log(max(float(singular[1]) if singular.size > 1 else 0.0, 1e-9 * reach) / reach)
        load = 0.0
        if strength is not None:
            ratio = strength.static_load_ratio(q)
            load = float(np.sum(ratio**2) + W_OVERLOAD * np.sum(np.maximum(ratio - SAFE_LOAD_RATIO, 0.0) ** 2))
            for s in LEAD_IN_FRACTIONS[:-1]:  # on the way from flat: only lifting against the load counts
                ratio, need = strength.static_load(s * q)
                lifting = need * q > 0.0
                load += W_OVERLOAD * float(np.sum(np.where(lifting, np.maximum(ratio - SAFE_LOAD_RATIO, 0.0), 0.0) ** 2))
        return load + W_MID * float(np.sum(((q - mid) / half) ** 2)) - W_MOBILITY * mobility

    hang = np.zeros(chain.nq)
    hang[0] = 0.7 * chain.lower_rad[0]  # the rest hanging from the first joint
    starts = [np.clip(s, lower, upper) for s in (*seeds, 0.3 * chain.upper_rad, 0.6 * chain.upper_rad,
                                                   0.6 * chain.lower_rad, hang, -hang)]
    from scipy.optimize import minimize  # 1 s to import: only a placed tip task pays it

    best = min((minimize(cost, s, method="L-BFGS-B", bounds=list(zip(lower, upper, strict=True)), options={"maxiter": 200})
                for s in starts), key=lambda r: r.fun)
    return np.asarray(best.x, dtype=float)


# Starts tried for the inverse kinematics of a single point: fractions of the way to each limit
# (several branches of the solution), beside the working configuration.
POINT_IK_START_FRACTIONS = (0.3, 0.6)


def least_loaded_ik(chain: Chain, target_m: np.ndarray, q_work: np.ndarray, strength: ChainStrength | None,
                    tolerance_m: float) -> IKResult:
    """Of the configurations that put the tip on ``target_m`` (found from several starts), the one
    whose static load on the pouches is least (the nearest to ``q_work`` without ``strength``);
    the closest miss when none reaches it."""
    starts = [q_work] + [f * limit for f in POINT_IK_START_FRACTIONS for limit in (chain.upper_rad, chain.lower_rad)]
    found = [solve_ik(chain, target_m, q0=q, tolerance_m=tolerance_m, restarts=0) for q in starts]
    found.append(solve_ik(chain, target_m, q0=q_work, tolerance_m=tolerance_m))
    reached = [r for r in found if r.success]
    if not reached:
        return min(found, key=lambda r: r.error_m)

    def load(r: IKResult) -> float:
        if strength is None:
            return float(np.linalg.norm(r.q - q_work))
        return float(np.max(np.abs(strength.static_load_ratio(r.q))))

    return min(reached, key=load)


def path_ik(chain: Chain, tip_m: np.ndarray, q_rest: np.ndarray, tolerance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (K x n, rad) putting the tip on each of ``tip_m`` (K x 3, m) in turn, and the
    distance (m) each misses by: warm-started, within the limits, drawn toward ``q_rest``."""
    model, data = chain.model, chain.scratch_data()
    fid = chain.frame_id(chain.end_effector_frame)
    lower, upper = chain.lower_rad, chain.upper_rad
    q = np.clip(q_rest, lower, upper).copy()
    out = np.empty((len(tip_m), chain.nq))
    miss = np.empty(len(tip_m))
    eye = np.eye(chain.nq)
    for row, target in enumerate(tip_m):
        err = np.inf
        for _ in range(PATH_IK_ITERATIONS):
            pin.framesForwardKinematics(model, data, q)
            e = target - data.oMf[fid].translation
            err = float(np.linalg.norm(e))
            if err <= tolerance_m:
                break
            jac = np.array(pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
            jac = jac.reshape(6, chain.nq)[:3]
            pinv = jac.T @ np.linalg.inv(jac @ jac.T + IK_DAMPING_M**2 * np.eye(3))
            dq = pinv @ e + (eye - pinv @ jac) @ (NULL_SPACE_GAIN * (q_rest - q))
            biggest = float(np.max(np.abs(dq)))
            if biggest > IK_MAX_STEP_RAD:
                dq *= IK_MAX_STEP_RAD / biggest
            q = np.clip(q + dq, lower, upper)
        out[row], miss[row] = q, err
    return out, miss
