"""What the chain simulator puts on each joint beyond the rigid links, as the numbers the robot
files carry (``<dynamics>`` in :mod:`kinematics.robot.urdf`, the joints and actuators of
:mod:`kinematics.robot.mjcf`).

Made from a design by :func:`kinematics.sim.robot_dynamics.robot_dynamics`, which reads them where
the simulator does; this module only holds them. SI, pressures in psi (docs/model.md §8).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Pouch:
    """One pouch of a joint: its torque on the joint is ``P (c_k (rest - theta) - c_b theta')``
    (docs/model.md (1)-(5) with ``k = c_k P``, ``b = c_b P``)."""

    c_k_nm_per_rad_psi: float
    c_b_nms_per_rad_psi: float
    rest_rad: float
    """where this pouch's spring rests: ``theta_max`` for the top pouch, ``theta_min`` for the bottom"""
    p_max_psi: float
    """the most its pump-channel sustains (DC gain x 12 V)"""


@dataclass(frozen=True)
class JointDynamics:
    """One joint's hinge, end stops, added inertia and two pouches."""

    name: str
    hinge_stiffness_nm_per_rad: float
    """the film hinge's passive spring, resting at 0 rad"""
    hinge_damping_nms_per_rad: float
    armature_kg_m2: float
    """inertia added to ``M_ii`` alone (the identified inertia less the layers'; 0 without one)"""
    stop_stiffness_nm_per_rad: float
    """the end stop beyond either limit: a spring resting on the limit and a damper"""
    stop_damping_nms_per_rad: float
    top: Pouch
    bottom: Pouch


@dataclass(frozen=True)
class RobotDynamics:
    """Every joint's dynamics (in the chain's joint order), gravity and the simulator's plant step."""

    joints: tuple[JointDynamics, ...]
    gravity_m_s2: tuple[float, float, float]
    """in the fabrication frame (z out of the top face)"""
    gravity_from: str
    """what set it: the design's ``hardware.gravity_direction``, or the default mounting"""
    plant_step_s: float
    """the chain simulator's plant step (one control period at 1 kHz)"""
