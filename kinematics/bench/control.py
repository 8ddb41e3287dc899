"""The estimator and controllers ``laminate run`` runs: the controller bank of
:mod:`kinematics.control.bank`, the one the chain simulator runs, fed the board's measured
sensor volts and pouch pressures (2 x n each) once per sampling interval.

The bank is made from what the design knows: each joint's identified values (else its pouch
geometry's), its sensor lines (``identified.sensors``, else the simulator's default sensors'),
its two pump-channels (``identified.pump``, else Table 2's), the link inertia about each axis, and
the stiffness it will be asked for (:mod:`kinematics.sim.design_plant`, as ``laminate simulate``);
its gains are designed for the loop's period (the sampling interval). The reference torque
``tau_ff`` is what the design's own model asks along the path: the chain's inverse dynamics under
the bench's gravity (``pin.rnea``, as the chain simulator), or on the single-joint model its
inertia times the path's acceleration.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from kinematics.bench.model import BenchModel
from kinematics.control.bank import ControllerBank, make_controller_bank
from kinematics.control.estimation import EstimatorParams, deterministic_estimate
from kinematics.plant.chain_dynamics import gravity_vector
from kinematics.plant.pump import sustained_pressure_psi
from kinematics.sim.feasibility import inverse_dynamics, path_derivatives

BenchControllerName = Literal["model-based", "hierarchical"]
BenchEstimatorName = Literal["kalman", "bayes"]
BENCH_CONTROLLERS = ("model-based", "hierarchical")
BENCH_ESTIMATORS = ("kalman", "bayes")


def p_max_psi(model: BenchModel) -> np.ndarray:
    """The most pressure the bank plans with per joint: its weaker pump's DC gain at 12 V, psi."""
    return np.array([sustained_pressure_psi(pair) for pair in model.pumps])


def make_bank(model: BenchModel, controller: str, estimator: str, stiffness_nm_per_rad: np.ndarray) -> ControllerBank:
    """The bank for the bench's joints at the sampling interval (``controller`` "none": estimates
    only, for a voltage program)."""
    inertia = np.array([j.inertia_kg_m2 for j in model.joints])
    return make_controller_bank(model.names, model.actuators, inertia, list(model.estimators), model.pumps,
                                np.asarray(stiffness_nm_per_rad, dtype=float), controller,  # type: ignore[arg-type]
                                estimator, model.hardware.sampling_interval_ms * 1e-3)  # type: ignore[arg-type]


def deterministic(estimators: list[EstimatorParams], sensor_v: np.ndarray) -> np.ndarray:
    """Eq (15) of every joint from (n, 2) sensor volts, rad (for the plots)."""
    return np.array([deterministic_estimate(e, float(v[0]), float(v[1])) for e, v in zip(estimators, sensor_v, strict=True)])


class PathTorques:
    """What the design's model asks of each joint along a reference path sampled every ``dt_s``:
    ``tau_ff`` and the desired rates, and the load the estimator expects at an estimate."""

    def __init__(self, model: BenchModel, q_rad: np.ndarray, dt_s: float) -> None:
        self.omega_rad_s, accel = path_derivatives(q_rad, dt_s)
        if model.single:
            self.tau_nm = model.joints[0].inertia_kg_m2 * accel
            self._gravity = None
        else:
            self._gravity = model.chain.model.copy()
            self._gravity.gravity.linear = gravity_vector(True, model.hardware.gravity_direction)
            self._data = self._gravity.createData()
            self.tau_nm = inverse_dynamics(self._gravity, q_rad, self.omega_rad_s, accel)
            self._weight_des = np.array([self.weight(q) for q in q_rad])

    def weight(self, q_rad: np.ndarray) -> np.ndarray:
        """Gravity's torque on each joint at ``q_rad`` (zeros on the single-joint model), N m."""
        if self._gravity is None:
            return np.zeros_like(q_rad)
        return pin.computeGeneralizedGravity(self._gravity, self._data, np.asarray(q_rad, dtype=float)).copy()

    def load(self, i: int, theta_hat_rad: np.ndarray) -> np.ndarray:
        """As the chain simulator: the path's dynamics with the weight where the chain was last
        estimated to be."""
        if self._gravity is None:
            return self.tau_nm[i]
        return self.tau_nm[i] + self.weight(theta_hat_rad) - self._weight_des[i]

