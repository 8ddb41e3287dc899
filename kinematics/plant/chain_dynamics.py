"""Coupled dynamics of a whole laminate chain driven by its pouch motors.

Every joint carries the lumped antagonistic pouch pair of docs/model.md §2, its torque on the
chain ``tau_i = -k0_i (q_i - theta_max_i) - k1_i (q_i - theta_min_i) - b_i v_i`` with
``k_j = c_kj P_j`` and ``b = c_b0 P0 + c_b1 P1``, plus the film hinge's own passive stiffness and
damping and stiff end stops at the joint limits. The links move by Pinocchio's rigid-body
dynamics with the inertias of the real layers.

Why not ``pin.aba`` on its own: mm-scale links weigh a gram or less, so a pouch spring of even
0.1 N m/rad gives modes near 1000 rad/s, where an explicit step of 1 ms blows up. The step here
is linearly implicit in the joint springs and dampers (which are diagonal):

    (M + dt B + dt^2 K) dv = dt (tau(q, v) - h(q, v)) - dt^2 K v,   v+ = v + dv,   q+ = q + dt v+

(backward Euler on the springs and dampers, which act at q+ and v+; explicit in the rigid-body
terms) with ``M`` from ``pin.crba`` and ``h`` (Coriolis, centrifugal and gravity) from
``pin.nonLinearEffects``. It is unconditionally stable for any stiffness, reduces to symplectic
Euler when the springs are off (so the free chain's energy stays bounded), and the damping is
applied here explicitly, since Pinocchio's ``aba`` ignores a model's joint damping. Pressures in psi, as in
the rest of :mod:`kinematics`; everything else SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kinematics.plant.compiled import kernel
from kinematics.plant.constants import DEFAULT_GRAVITY_DIRECTION as DEFAULT_GRAVITY_DIRECTION
from kinematics.plant.constants import PASSIVE_DAMPING_NMS_PER_RAD as PASSIVE_DAMPING_NMS_PER_RAD
from kinematics.plant.constants import PASSIVE_STIFFNESS_NM_PER_RAD as PASSIVE_STIFFNESS_NM_PER_RAD
from kinematics.plant.constants import STANDARD_GRAVITY_M_S2 as STANDARD_GRAVITY_M_S2
from kinematics.plant.constants import gravity_vector as gravity_vector
from kinematics.plant.pouch import STOP_DAMPING_NMS_PER_RAD, STOP_STIFFNESS_NM_PER_RAD
from kinematics.robot.chain import Chain

# The film hinge's passive spring and damper, gravity: kinematics.plant.constants.
# The links collide at the joint's angle limits: a stiff spring-damper stop, the same one the
# single-joint simulator uses (the implicit step keeps it stable however stiff).


@dataclass(frozen=True)
class ChainActuators:
    """Per-joint lumped pouch parameters as arrays over the chain's joints (tree order)."""

    c_k0_nm_per_rad_psi: np.ndarray
    c_k1_nm_per_rad_psi: np.ndarray
    c_b0_nms_per_rad_psi: np.ndarray
    c_b1_nms_per_rad_psi: np.ndarray
    theta_min_rad: np.ndarray
    theta_max_rad: np.ndarray
    passive_k_nm_per_rad: np.ndarray
    passive_b_nms_per_rad: np.ndarray

    @property
    def n(self) -> int:
        return int(self.theta_min_rad.size)

    def stiffness(self, p0_psi: np.ndarray, p1_psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Spring constants of the two pouches, N m/rad."""
        return self.c_k0_nm_per_rad_psi * p0_psi, self.c_k1_nm_per_rad_psi * p1_psi

    def table(self) -> np.ndarray:
        """The parameters as the rows :func:`joint_spring_parts` reads (8 x n)."""
        return np.array([self.c_k0_nm_per_rad_psi, self.c_k1_nm_per_rad_psi, self.c_b0_nms_per_rad_psi,
                         self.c_b1_nms_per_rad_psi, self.theta_min_rad, self.theta_max_rad, self.passive_k_nm_per_rad,
                         self.passive_b_nms_per_rad], dtype=float)

    def torque(self, q: np.ndarray, v: np.ndarray, p0_psi: np.ndarray, p1_psi: np.ndarray) -> np.ndarray:
        """Pouch, hinge and end-stop torque on each joint, N m (:func:`joint_spring_parts`)."""
        k, b, tau0 = parts = np.empty((3, self.n))
        joint_spring_parts(self.table(), p0_psi, p1_psi, q, STOP_STIFFNESS_NM_PER_RAD, STOP_DAMPING_NMS_PER_RAD, parts)
        return tau0 - k * q - b * v


@kernel
def joint_spring_parts(table: np.ndarray, p0_psi: np.ndarray, p1_psi: np.ndarray, q: np.ndarray, stop_k: float,
                       stop_b: float, parts: np.ndarray) -> None:  # pragma: no cover - compiled
    """The joint torque ``tau = tau0 - k q - b v`` of every joint about the current state, into
    ``parts`` (3 x n: k N m/rad, b N m s/rad, tau0 N m): the pouch springs ``k_j = c_kj P_j`` and
    dampers, the hinge's passive ones, and the end stops (a spring-damper ``stop_k``, ``stop_b``
    acting only beyond a limit, resting on it). ``table`` is :meth:`ChainActuators.table`. The one
    spring torque of the chain simulator and of :meth:`ChainActuators.torque`."""
    c_k0, c_k1, c_b0, c_b1, theta_min, theta_max, passive_k, passive_b = (
        table[0], table[1], table[2], table[3], table[4], table[5], table[6], table[7])
    k, b, tau0 = parts[0], parts[1], parts[2]
    for i in range(q.shape[0]):
        k0 = c_k0[i] * p0_psi[i]
        k1 = c_k1[i] * p1_psi[i]
        k[i] = k0 + k1 + passive_k[i]
        b[i] = c_b0[i] * p0_psi[i] + c_b1[i] * p1_psi[i] + passive_b[i]
        tau0[i] = k0 * theta_max[i] + k1 * theta_min[i]
        if q[i] > theta_max[i]:
            k[i] += stop_k
            b[i] += stop_b
            tau0[i] += stop_k * theta_max[i]
        elif q[i] < theta_min[i]:
            k[i] += stop_k
            b[i] += stop_b
            tau0[i] += stop_k * theta_min[i]


class ChainPlant:
    """The chain's rigid-body dynamics with pouch torques, stepped by the implicit scheme above."""

    def __init__(self, chain: Chain, actuators: ChainActuators, gravity_m_s2: np.ndarray) -> None:
        if actuators.n != chain.nq:
            raise ValueError(f"{actuators.n} actuators for {chain.nq} joints")
        self.chain = chain
        self.model = chain.model.copy()
        self.model.gravity.linear = np.asarray(gravity_m_s2, dtype=float)
        self.data = self.model.createData()
        self.actuators = actuators
        self._diagonal = np.diag_indices(chain.nq)
        self._table = actuators.table()
        self._parts = np.empty((3, chain.nq))
        self._k, self._b, self._tau0 = self._parts  # views, made once

    def step(self, q: np.ndarray, v: np.ndarray, p0_psi: np.ndarray, p1_psi: np.ndarray,
             dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q rad, v rad/s) by ``dt_s`` at frozen pressures: the simulator's step."""
        joint_spring_parts(self._table, p0_psi, p1_psi, q, STOP_STIFFNESS_NM_PER_RAD, STOP_DAMPING_NMS_PER_RAD, self._parts)
        return self.step_linear(q, v, self._k, self._b, self._tau0, dt_s)

    def step_linear(self, q: np.ndarray, v: np.ndarray, k: np.ndarray, b: np.ndarray, tau0: np.ndarray,
                    dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance by ``dt_s`` with the joint torque ``tau0 - k q - b v`` (k, b, tau0 per joint)."""
        model, data = self.model, self.data
        pin.crba(model, data, q)  # fills data.M (upper triangle), which the Cholesky reads
        data.M[self._diagonal] += dt_s * b + (dt_s * dt_s) * k
        pin.cholesky.decompose(model, data)
        h = pin.nonLinearEffects(model, data, q, v)
        # backward Euler on the springs: they act at q+ = q + dt v+, hence the -dt^2 k v term
        dv = pin.cholesky.solve(model, data, dt_s * (tau0 - k * q - b * v - h) - (dt_s * dt_s) * k * v)
        v_next = v + dv
        return q + dt_s * v_next, v_next

    def acceleration(self, q: np.ndarray, v: np.ndarray, p0_psi: np.ndarray, p1_psi: np.ndarray) -> np.ndarray:
        """Forward dynamics by ``pin.aba`` with the pouch torques applied explicitly, rad/s^2."""
        return pin.aba(self.model, self.data, q, v, self.actuators.torque(q, v, p0_psi, p1_psi))

    def energy_j(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic plus gravitational energy of the links, J (pouch springs excluded)."""
        kinetic = pin.computeKineticEnergy(self.model, self.data, q, v)
        potential = pin.computePotentialEnergy(self.model, self.data, q)
        return float(kinetic + potential)

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        """Joint torques that hold the chain still at ``q`` against gravity, N m."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()
