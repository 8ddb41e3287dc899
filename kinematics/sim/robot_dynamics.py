"""A design's joints as the chain simulator runs them, for the robot files ``laminate build``
writes (:mod:`kinematics.robot.mjcf`, the URDF's ``<dynamics>``): the same values the simulator
reads (:func:`kinematics.sim.design_plant.chain_model`), from modules with no compiled code, so a
build loads neither numba nor scipy. ``tests/test_mjcf.py`` holds the two to each other.
"""

from __future__ import annotations

from kinematics.plant.constants import (
    DEFAULT_GRAVITY_DIRECTION,
    PASSIVE_DAMPING_NMS_PER_RAD,
    PASSIVE_STIFFNESS_NM_PER_RAD,
    STOP_DAMPING_NMS_PER_RAD,
    STOP_STIFFNESS_NM_PER_RAD,
    THESIS_A_P_PSI_PER_V,
    V_MAX_V,
    gravity_vector,
    with_identified_inertia,
)
from kinematics.robot.chain import Chain, build_chain
from kinematics.robot.joint_dynamics import JointDynamics, Pouch, RobotDynamics
from kinematics.sim.defaults import CONTROL_PERIOD_S
from laminate.joint_physics import lumped_parameters
from laminate.layout.layers.paths import Laminate


def pump_gains_psi_per_v(identified: object) -> tuple[float, float]:
    """The DC gains of a joint's (top, bottom) pump-channels, psi/V: an identified pump's A_p
    diagonal (the simulator's channel is fitted to it, :func:`kinematics.sim.design_plant.pump_channel`),
    else Table 2's pump, whose ``b_m`` is chosen to give A_p[0][0] (docs/model.md §8, Pump)."""
    pump = getattr(identified, "pump", None)
    if pump is None:
        return THESIS_A_P_PSI_PER_V[0][0], THESIS_A_P_PSI_PER_V[0][0]
    (a00, _), (_, a11) = pump.a_p_psi_per_v
    return float(a00), float(a11)


def robot_dynamics(laminate: Laminate, chain: Chain | None = None) -> RobotDynamics:
    """Every joint's pouches (identified, else geometry), hinge, end stops and armature (what an
    identified inertia adds), the mounting's gravity (``hardware.gravity_direction``, else lying
    flat, top up) and the simulator's plant step; ``chain`` is :func:`build_chain` of ``laminate``."""
    chain = chain if chain is not None else build_chain(laminate)
    design = laminate.design
    specs = [laminate.linkage.joint(name).spec for name in chain.joint_names]
    given = {i: float(s.identified.inertia_kg_m2) for i, s in enumerate(specs)
             if s.identified is not None and s.identified.inertia_kg_m2 is not None}
    armature = with_identified_inertia(chain, given)[0].model.armature
    joints = []
    for i, (spec, limits) in enumerate(zip(specs, chain.joints, strict=True)):
        p = lumped_parameters(design, spec)
        top_gain, bottom_gain = pump_gains_psi_per_v(spec.identified)
        joints.append(JointDynamics(
            name=spec.name,
            hinge_stiffness_nm_per_rad=PASSIVE_STIFFNESS_NM_PER_RAD,
            hinge_damping_nms_per_rad=PASSIVE_DAMPING_NMS_PER_RAD,
            armature_kg_m2=float(armature[i]),
            stop_stiffness_nm_per_rad=STOP_STIFFNESS_NM_PER_RAD,
            stop_damping_nms_per_rad=STOP_DAMPING_NMS_PER_RAD,
            top=Pouch(p.c_k0_nm_per_rad_psi, p.c_b0_nms_per_rad_psi, limits.upper_rad, top_gain * V_MAX_V),
            bottom=Pouch(p.c_k1_nm_per_rad_psi, p.c_b1_nms_per_rad_psi, limits.lower_rad, bottom_gain * V_MAX_V),
        ))
    hardware = design.hardware
    direction = hardware.gravity_direction if hardware is not None else DEFAULT_GRAVITY_DIRECTION
    gx, gy, gz = (float(g) for g in gravity_vector(True, direction))
    source = ("the design's hardware.gravity_direction" if hardware is not None
              else "the default mounting: lying flat, top up (no hardware section)")
    return RobotDynamics(tuple(joints), (gx, gy, gz), source, CONTROL_PERIOD_S)
