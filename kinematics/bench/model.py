"""What the bench knows about a design before it has measured anything: its joints as the
simulators model them (:mod:`kinematics.sim.design_plant`: identified values, else the pouch
geometry's and the defaults), its chain, and its hardware section's signal chain."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from kinematics.bench.conditioning import Conditioning, conditioning_of
from kinematics.control.estimation import EstimatorParams
from kinematics.plant.chain_dynamics import ChainActuators, gravity_vector
from kinematics.plant.pouch import JointParams
from kinematics.plant.sensors import DualSensorParams
from kinematics.robot.chain import Chain, build_chain
from kinematics.sim.design_plant import PumpPair, chain_model, design_joint_params
from laminate.design.hardware import Hardware
from laminate.design.spec import Design
from laminate.whatif.laid_out import laid_out


@dataclass(frozen=True)
class BenchModel:
    design: Design
    hardware: Hardware
    names: tuple[str, ...]
    """the joints in the chain's order"""
    joints: tuple[JointParams, ...]
    """the design's values: identified, else the pouch geometry's; inertia about each axis"""
    chain: Chain
    """with the joints' identified inertias (:func:`kinematics.sim.design_plant.with_identified_inertia`)"""
    actuators: ChainActuators
    conditioning: Conditioning
    sensors: tuple[DualSensorParams, ...]
    """the design's sensors (:func:`kinematics.sim.design_plant.sensors_of`)"""
    estimators: tuple[EstimatorParams, ...]
    """each joint's sensor lines and variances, as its estimator reads them"""
    pumps: tuple[PumpPair, ...]
    """each joint's (top, bottom) pump-channels (:func:`kinematics.sim.design_plant.pumps_of`)"""

    @property
    def single(self) -> bool:
        """A one-joint design: simulated by the single-joint model (no gravity, its inertia)."""
        return len(self.names) == 1

    def gravity_chain(self) -> tuple[pin.Model, pin.Data] | tuple[None, None]:
        """A copy of the chain's Pinocchio model under the bench's gravity, and its data: for the
        torque the rest of the chain asks of a joint's pouches (``pin.rnea``). (None, None) for a
        single joint, whose model has no gravity."""
        if self.single:
            return None, None
        chain = self.chain.model.copy()
        chain.gravity.linear = gravity_vector(True, self.hardware.gravity_direction)
        return chain, chain.createData()


def bench_model(design: Design) -> BenchModel:
    """The bench model of ``design``. Raises DesignError when it has no ``hardware:`` section."""
    if design.hardware is None:
        raise design.error("this command needs the design's hardware: section (board, wiring per joint); see the README's Bench")
    laminate = laid_out(design)
    model = chain_model(laminate, build_chain(laminate))
    chain, actuators = model.chain, model.actuators
    names = tuple(chain.joint_names)
    if len(names) == 1:
        joints: tuple[JointParams, ...] = (design_joint_params(design),)
    else:
        inertia = np.diag(pin.crba(chain.model, chain.model.createData(), chain.neutral()))
        joints = tuple(
            JointParams(float(actuators.c_k0_nm_per_rad_psi[i]), float(actuators.c_k1_nm_per_rad_psi[i]),
                        float(actuators.c_b0_nms_per_rad_psi[i]), float(actuators.c_b1_nms_per_rad_psi[i]),
                        float(actuators.theta_min_rad[i]), float(actuators.theta_max_rad[i]), float(inertia[i]))
            for i in range(len(names)))
    actuators = replace(actuators, theta_min_rad=np.array([j.theta_min_rad for j in joints]),
                        theta_max_rad=np.array([j.theta_max_rad for j in joints]))
    return BenchModel(design, design.hardware, names, joints, chain, actuators, conditioning_of(design.hardware, list(names)),
                      model.sensors, model.estimators, model.pumps)
