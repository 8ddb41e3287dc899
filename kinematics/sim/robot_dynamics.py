"""A design's joints as the chain simulator runs them, for the robot files ``laminate build``
writes (:mod:`kinematics.robot.mjcf`, the URDF's ``<dynamics>``): read where the simulator reads
them (:func:`kinematics.sim.design_plant.chain_model`), so an exported robot is the simulated one.
"""

from __future__ import annotations

from kinematics.plant.chain_dynamics import DEFAULT_GRAVITY_DIRECTION, gravity_vector
from kinematics.plant.pouch import STOP_DAMPING_NMS_PER_RAD, STOP_STIFFNESS_NM_PER_RAD
from kinematics.plant.pump import sustained_pressure_psi
from kinematics.robot.chain import Chain, build_chain
from kinematics.robot.joint_dynamics import JointDynamics, Pouch, RobotDynamics
from kinematics.sim.chain import ChainSimConfig
from kinematics.sim.design_plant import chain_model
from laminate.geometry import Laminate


def robot_dynamics(laminate: Laminate, chain: Chain | None = None) -> RobotDynamics:
    """Every joint's pouches (identified, else geometry), hinge, end stops and armature (what an
    identified inertia adds), the mounting's gravity (``hardware.gravity_direction``, else lying
    flat, top up) and the simulator's plant step; ``chain`` is :func:`build_chain` of ``laminate``."""
    model = chain_model(laminate, chain if chain is not None else build_chain(laminate))
    a = model.actuators
    armature = model.chain.model.armature
    joints = tuple(
        JointDynamics(
            name=name,
            hinge_stiffness_nm_per_rad=float(a.passive_k_nm_per_rad[i]),
            hinge_damping_nms_per_rad=float(a.passive_b_nms_per_rad[i]),
            armature_kg_m2=float(armature[i]),
            stop_stiffness_nm_per_rad=STOP_STIFFNESS_NM_PER_RAD,
            stop_damping_nms_per_rad=STOP_DAMPING_NMS_PER_RAD,
            top=Pouch(float(a.c_k0_nm_per_rad_psi[i]), float(a.c_b0_nms_per_rad_psi[i]), float(a.theta_max_rad[i]),
                      sustained_pressure_psi((model.pumps[i][0],))),
            bottom=Pouch(float(a.c_k1_nm_per_rad_psi[i]), float(a.c_b1_nms_per_rad_psi[i]), float(a.theta_min_rad[i]),
                         sustained_pressure_psi((model.pumps[i][1],))),
        )
        for i, name in enumerate(model.chain.joint_names)
    )
    hardware = laminate.design.hardware
    direction = hardware.gravity_direction if hardware is not None else DEFAULT_GRAVITY_DIRECTION
    gx, gy, gz = (float(g) for g in gravity_vector(True, direction))
    source = ("the design's hardware.gravity_direction" if hardware is not None
              else "the default mounting: lying flat, top up (no hardware section)")
    config = ChainSimConfig()
    return RobotDynamics(joints, (gx, gy, gz), source, config.dt_s / config.plant_substeps)
