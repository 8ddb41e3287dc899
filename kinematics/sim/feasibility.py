"""What a desired joint path asks of each joint's pouches, and whether they can give it.

Along the path the chain's inverse dynamics (``pin.rnea`` at the desired angles, rates and
accelerations: gravity, coupling and inertia) is the torque each joint must exert; the pouch
springs must supply it plus what the hinge's own spring and the damping take
(:func:`spring_demand`). At its pumps' largest sustained pressure ``p_max`` (their DC gain times
12 V) a joint's springs exert between ``-c1 p_max (theta - theta_min)`` and
``c0 p_max (theta_max - theta)`` (:func:`kinematics.plant.pouch.torque_range_nm`); a path may
plan on :data:`FEEDFORWARD_HEADROOM` of that, leaving the rest to feedback. Pressures psi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinematics.plant.chain_dynamics import ChainActuators
from kinematics.plant.pouch import feedforward_pressures, torque_range_nm
from kinematics.robot.chain import Chain
from kinematics.sim.errors import InfeasiblePath, TaskError

# A path may ask each joint for at most this fraction of what its pouches give, leaving the rest
# (10 %) to the feedback loops for what the model gets wrong.
FEEDFORWARD_HEADROOM = 0.9


@dataclass(frozen=True)
class PathDemand:
    """The reference signals of a joint path (rows are control instants) and its torques."""

    q_rad: np.ndarray
    omega_rad_s: np.ndarray
    accel_rad_s2: np.ndarray
    tau_nm: np.ndarray
    """inverse dynamics: the torque each joint must exert along the path (T x n), N m"""
    spring_nm: np.ndarray
    """what the pouch springs must exert: tau plus the hinge spring and the damping, N m"""


def path_derivatives(q_rad: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(rates rad/s, accelerations rad/s^2) of a sampled path, by central differences."""
    if q_rad.shape[0] < 3:
        return np.zeros_like(q_rad), np.zeros_like(q_rad)
    omega = np.gradient(q_rad, dt_s, axis=0)
    return omega, np.gradient(omega, dt_s, axis=0)


def inverse_dynamics(model: pin.Model, q_rad: np.ndarray, omega_rad_s: np.ndarray, accel_rad_s2: np.ndarray) -> np.ndarray:
    """``pin.rnea`` at every sample (T x n), N m; ``model`` carries the gravity."""
    data = model.createData()
    return np.array([pin.rnea(model, data, q, v, a) for q, v, a in zip(q_rad, omega_rad_s, accel_rad_s2, strict=True)])


def spring_demand(actuators: ChainActuators, q_rad: np.ndarray, omega_rad_s: np.ndarray, tau_nm: np.ndarray,
                  k_nm_per_rad: np.ndarray) -> np.ndarray:
    """The torque the pouch springs must exert (T x n, N m): ``tau`` plus the hinge's spring and
    the pouch and hinge damping along the path (the damping at the pressures (22)-(23) give)."""
    a = actuators
    p0, p1 = feedforward_pressures.py_func(q_rad, k_nm_per_rad, a.c_k0_nm_per_rad_psi, a.c_k1_nm_per_rad_psi,
                                           a.theta_min_rad, a.theta_max_rad)
    damping = (a.c_b0_nms_per_rad_psi * np.maximum(p0, 0.0) + a.c_b1_nms_per_rad_psi * np.maximum(p1, 0.0)
               + a.passive_b_nms_per_rad)
    return tau_nm + a.passive_k_nm_per_rad * q_rad + damping * omega_rad_s


def path_demand(model: pin.Model, actuators: ChainActuators, q_rad: np.ndarray, k_nm_per_rad: np.ndarray,
                dt_s: float) -> PathDemand:
    """The rates, accelerations and torques of the joint path ``q_rad`` (T x n, sampled every
    ``dt_s``) on ``model`` (gravity included)."""
    omega, accel = path_derivatives(q_rad, dt_s)
    tau = inverse_dynamics(model, q_rad, omega, accel)
    return PathDemand(q_rad, omega, accel, tau, spring_demand(actuators, q_rad, omega, tau, k_nm_per_rad))


def check_feasible(chain: Chain, actuators: ChainActuators, demand: PathDemand, t_s: np.ndarray, p_max_psi: np.ndarray,
                   window: np.ndarray, parameter: str | None = None, headroom: float = FEEDFORWARD_HEADROOM) -> None:
    """Raise :class:`InfeasiblePath` at the first instant of ``window`` (a mask of the samples the
    task must meet) where a joint's springs cannot give what the path asks at its pumps' largest
    sustained pressure (``p_max_psi``, per joint), or a :class:`TaskError` where the path leaves
    the joint limits."""
    q = demand.q_rad
    outside = ((q < chain.lower_rad - 1e-9) | (q > chain.upper_rad + 1e-9)) & window[:, None]
    if outside.any():
        k, i = np.argwhere(outside)[0]
        raise TaskError(f"joint {chain.joint_names[i]!r} would go to {np.degrees(q[k, i]):.1f} deg at t = {t_s[k]:.3f} s, "
                        f"outside its limits [{np.degrees(chain.lower_rad[i]):.1f}, {np.degrees(chain.upper_rad[i]):.1f}] deg",
                        parameter, float(q[k, i]), (float(chain.lower_rad[i]), float(chain.upper_rad[i])), int(k))
    a = actuators
    lo, hi = torque_range_nm(q, a.c_k0_nm_per_rad_psi, a.c_k1_nm_per_rad_psi, a.theta_min_rad, a.theta_max_rad, p_max_psi)
    need = demand.spring_nm
    short = ((need > headroom * hi) | (need < headroom * lo)) & window[:, None]
    if short.any():
        k, i = np.argwhere(short)[0]
        available = hi[k, i] if need[k, i] > 0 else lo[k, i]
        raise InfeasiblePath(parameter, chain.joint_names[i], float(t_s[k]), float(q[k, i]), float(need[k, i]),
                             float(available), float(np.broadcast_to(p_max_psi, q.shape[1:])[i]), int(k))


def load_ratio(actuators: ChainActuators, q_rad: np.ndarray, spring_nm: np.ndarray, p_max_psi: np.ndarray) -> np.ndarray:
    """What each joint's springs must exert as a fraction of what they can that way (... x n)."""
    a = actuators
    lo, hi = torque_range_nm(q_rad, a.c_k0_nm_per_rad_psi, a.c_k1_nm_per_rad_psi, a.theta_min_rad, a.theta_max_rad,
                             p_max_psi)
    return np.where(spring_nm >= 0.0, spring_nm / np.maximum(hi, 1e-15), spring_nm / np.minimum(lo, -1e-15))
