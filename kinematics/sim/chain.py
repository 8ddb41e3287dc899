"""Fixed-step, seeded simulation of a whole chain: pumps, channels, sensors, estimators and the
decentralised controllers of every joint driving the Pinocchio chain.

Timing as in :mod:`kinematics.sim.joint`: the controllers run every ``dt_s`` (1 kHz by
default) and hold their voltages over the period; each pump-channel advances by its exact ZOH
discretisation and its pressure is kept non-negative; the links advance ``plant_substeps``
times per period by :class:`kinematics.plant.chain_dynamics.ChainPlant` at the pressures of the end of
the period. Pressures in psi; everything else SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from kinematics.control.bank import (
    CHAIN_HIERARCHICAL_GAINS,
    O_V_BOTTOM,
    O_V_TOP,
    PRESSURE_BOTTOM,
    PRESSURE_TOP,
    R_LOAD,
    R_Q_FEEDBACK,
    R_V_FEEDBACK,
    SENSOR_BOTTOM,
    SENSOR_TOP,
    BankEstimator,
    ControllerBank,
    make_controller_bank,
)
from kinematics.control.controllers import HierarchicalGains
from kinematics.plant.chain_dynamics import DEFAULT_GRAVITY_DIRECTION, ChainPlant, gravity_vector
from kinematics.robot.chain import Chain
from kinematics.sim.actuation import advance_pumps, chain_hardware, sense
from kinematics.sim.chain_tasks import ChainTrajectory
from kinematics.sim.defaults import CONTROL_PERIOD_S, OPEN_LOOP_VOLTAGES_V
from kinematics.sim.design_plant import ChainModel
from kinematics.sim.feasibility import path_demand
from laminate.joint_physics.units import KPA_PER_PSI

ChainController = Literal["model-based", "hierarchical", "open-loop"]
CHAIN_CONTROLLERS: tuple[str, ...] = ("model-based", "hierarchical", "open-loop")
CHAIN_ESTIMATORS: tuple[str, ...] = ("kalman", "bayes")


@dataclass(frozen=True)
class ChainSimConfig:
    dt_s: float = CONTROL_PERIOD_S
    """control period, s (1 kHz)"""
    plant_substeps: int = 1
    gravity: bool = True
    gravity_direction: tuple[float, float, float] = DEFAULT_GRAVITY_DIRECTION
    controller: ChainController = "model-based"
    estimator: BankEstimator = "kalman"
    voltages_v: tuple[float, float] = OPEN_LOOP_VOLTAGES_V
    """open loop: (top, bottom) pump voltage of every joint, V"""
    seed: int = 0
    feedback: Literal["filter", "true"] = "filter"
    """what the controller sees: each joint's estimate (its filter), or the true angle"""
    hierarchical_gains: HierarchicalGains = CHAIN_HIERARCHICAL_GAINS


@dataclass(frozen=True)
class ChainRun:
    """Time series of a run (rows are control instants)."""

    trajectory: ChainTrajectory
    t_s: np.ndarray
    q_rad: np.ndarray
    v_rad_s: np.ndarray
    q_hat_rad: np.ndarray
    pressure_psi: np.ndarray
    """T x 2 x n (top, bottom)"""
    pressure_demand_psi: np.ndarray
    voltage_v: np.ndarray
    """T x 2 x n"""
    tip_m: np.ndarray
    """T x 3"""
    stiffness_nm_per_rad: np.ndarray
    joint_names: tuple[str, ...]
    config: ChainSimConfig
    gains: dict[str, Any]
    """the controller bank's gains, bandwidths and margins (:meth:`ControllerBank.gains_report`)"""
    sensed: tuple[bool, ...] = ()
    """per joint, whether it has angle sensors (() for all); an unsensed joint's estimate is its
    reference, which its controller acts on (open loop on the angle)"""

    def metrics(self) -> dict[str, Any]:
        """RMS errors over the tracking window (after any lead-in) and the final state."""
        w = self.trajectory.tracking
        err = (self.q_rad - self.trajectory.q_rad)[w]
        final = self.pressure_psi[-1]
        sensed = np.array(self.sensed, dtype=bool) if self.sensed else np.ones(len(self.joint_names), dtype=bool)
        estimate_err = (self.q_hat_rad - self.q_rad)[w][:, sensed]
        out: dict[str, Any] = {  # a JSON document (metrics.json)
            "tracking_from_s": float(self.trajectory.settle_s),
            "rms_angle_error_rad": float(np.sqrt(np.mean(err**2))),
            "rms_angle_error_rad_per_joint": {n: float(np.sqrt(np.mean(err[:, i] ** 2))) for i, n in enumerate(self.joint_names)},
            "rms_estimate_error_rad": float(np.sqrt(np.mean(estimate_err**2))) if sensed.any() else None,
            "rms_stiffness_error": float(np.sqrt(np.mean((self.stiffness_nm_per_rad - self.trajectory.k_nm_per_rad)[w] ** 2))),
            "final_angle_rad": {n: float(self.q_rad[-1, i]) for i, n in enumerate(self.joint_names)},
            "final_pressures_kpa": {n: [float(final[0, i]) * KPA_PER_PSI, float(final[1, i]) * KPA_PER_PSI]
                                    for i, n in enumerate(self.joint_names)},
            "final_pressures_psi": {n: [float(final[0, i]), float(final[1, i])] for i, n in enumerate(self.joint_names)},
            "max_voltage_v": float(self.voltage_v.max()),
            "min_voltage_v": float(self.voltage_v.min()),
        }
        if self.trajectory.tip_m is not None:
            tip_err = np.linalg.norm(self.tip_m[w] - self.trajectory.tip_m[w], axis=1)
            out["rms_tip_error_mm"] = float(np.sqrt(np.mean(tip_err**2)) * 1e3)
            out["max_tip_error_mm"] = float(tip_err.max() * 1e3)
        return out


def working_inertia(chain: Chain, trajectory: ChainTrajectory) -> np.ndarray:
    """Each joint's link inertia about its axis (the diagonal of ``pin.crba``, kg m^2) at the
    working configuration: the median of the desired path over its tracking window."""
    q_work = np.median(trajectory.q_rad[trajectory.tracking], axis=0)
    model = chain.model
    data = model.createData()
    inertia = np.diag(pin.crba(model, data, q_work)).copy()
    return inertia


def controller_bank(model: ChainModel, trajectory: ChainTrajectory, config: ChainSimConfig) -> ControllerBank:
    """The bank the simulator runs on ``trajectory``: designed at its working configuration and
    its stiffness."""
    controller = {"open-loop": "none"}.get(config.controller, config.controller)
    return make_controller_bank(model.chain.joint_names, model.actuators, working_inertia(model.chain, trajectory),
                                model.estimators, model.pumps,
                                trajectory.k_nm_per_rad[trajectory.tracking][0], controller,  # type: ignore[arg-type]
                                config.estimator, config.dt_s, config.hierarchical_gains)


def simulate_chain(model: ChainModel, trajectory: ChainTrajectory, config: ChainSimConfig = ChainSimConfig()) -> ChainRun:
    """Run ``trajectory`` on the chain; seeded, so the same inputs give the same run. Every
    period: the simulated sensors, the controller bank (:mod:`kinematics.control.bank`) fed
    with them and the measured pressures, the pumps at its voltages, the links."""
    chain, act = model.chain, model.actuators
    n, t, dt = chain.nq, trajectory.t_s, config.dt_s
    steps = t.size
    if steps > 1 and not math.isclose(t[1] - t[0], dt, rel_tol=1e-9):
        raise ValueError("the trajectory must be sampled at the control period")
    plant = ChainPlant(chain, act, gravity_vector(config.gravity, config.gravity_direction))
    sub_dt = dt / config.plant_substeps
    bank = controller_bank(model, trajectory, config)
    hardware = chain_hardware(model.sensors, model.pumps, dt)
    demand = path_demand(plant.model, act, trajectory.q_rad, trajectory.k_nm_per_rad, dt)
    reference = np.stack([trajectory.q_rad, demand.omega_rad_s, trajectory.k_nm_per_rad, demand.tau_nm], axis=1)
    open_loop = config.controller == "open-loop"
    blind = model.unsensed()  # joints without sensors: each feeds back its own reference (no feedback acts)
    # what the path asks beyond holding the chain's weight; the filter adds the weight where the
    # chain was last estimated to be (with no path to follow, the weight alone)
    gravity = plant.model.createData()
    beyond_weight = (np.zeros((steps, n)) if open_loop else
                     demand.tau_nm - np.array([pin.computeGeneralizedGravity(plant.model, gravity, q_des)
                                               for q_des in trajectory.q_rad]))
    volts_open = np.broadcast_to(np.asarray(config.voltages_v, dtype=float)[:, None], (2, n)).copy()
    volts = volts_open if open_loop else bank.output[O_V_TOP:O_V_BOTTOM + 1]  # a view the bank writes
    noise = hardware.draw_noise(np.random.default_rng(config.seed), steps)
    play_state = np.zeros((2, n))
    sensed, measured_p = bank.measured[SENSOR_TOP:SENSOR_BOTTOM + 1], bank.measured[PRESSURE_TOP:PRESSURE_BOTTOM + 1]
    given, load, theta_hat = bank.reference[:4], bank.reference[R_LOAD], bank.theta_hat_rad  # views
    pumps = np.zeros((3, 2 * n))  # per pump-channel: motor torque N m, speed rad/s, pouch pressure psi
    pressure = pumps[2].reshape(2, n)  # a view: always the current pouch pressures
    q, v = np.zeros(n), np.zeros(n)
    out_q, out_v, out_qh = np.empty((steps, n)), np.empty((steps, n)), np.empty((steps, n))
    out_p, out_pd, out_u = np.empty((steps, 2, n)), np.zeros((steps, 2, n)), np.zeros((steps, 2, n))
    for k in range(steps):
        out_q[k], out_v[k], out_p[k] = q, v, pressure
        sense(hardware.sensors, play_state, q, noise[k], sensed)
        measured_p[:] = pressure
        given[:] = reference[k]
        seen = np.where(blind, given[0], theta_hat) if blind.any() else theta_hat  # an unsensed joint is where it is asked to be
        np.add(beyond_weight[k], pin.computeGeneralizedGravity(plant.model, gravity, seen), out=load)
        if config.feedback == "true":
            bank.reference[R_Q_FEEDBACK], bank.reference[R_V_FEEDBACK] = q, v
        if blind.any():
            bank.reference[R_Q_FEEDBACK, blind], bank.reference[R_V_FEEDBACK, blind] = given[0, blind], given[1, blind]
        bank.compute()
        out_qh[k], out_u[k], out_pd[k] = np.where(blind, given[0], theta_hat), volts, bank.pressure_demand_psi
        advance_pumps(hardware.ad, hardware.bd, pumps, volts)
        for _ in range(config.plant_substeps):
            q, v = plant.step(q, v, pressure[0], pressure[1], sub_dt)
    tips = tip_positions(chain, out_q)
    stiffness = act.c_k0_nm_per_rad_psi * out_p[:, 0] + act.c_k1_nm_per_rad_psi * out_p[:, 1]
    return ChainRun(trajectory, t, out_q, out_v, out_qh, out_p, out_pd, out_u, tips, stiffness, chain.joint_names, config,
                    bank.gains_report(), model.sensed)


def tip_positions(chain: Chain, q_rad: np.ndarray) -> np.ndarray:
    """The tip (end-effector point) at every configuration of ``q_rad`` (T x n), m (T x 3)."""
    data = chain.model.createData()
    frame = chain.frame_id(chain.end_effector_frame)
    out = np.empty((q_rad.shape[0], 3))
    for k, q in enumerate(q_rad):
        pin.framesForwardKinematics(chain.model, data, q)
        out[k] = data.oMf[frame].translation
    return out
