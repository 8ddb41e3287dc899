"""Joint physics from pouch geometry: angle limits, torque curves, lumped parameters, inverse design.

The model is docs/model.md §6: Niiyama's pouch (Soft Robotics 2015: inextensible film, flat length
``l``, width ``D``, inflation half-angle ``t`` from 0 flat to pi/2 round) whose bonded ends are
carried by the two links of a rotary joint, the pouch a straight chord between them. Two joint
kinematics: a pin hinge and an arc flexure over the gap. Everything inside is SI (m, Pa, rad, N m,
m^3); the spec's mm, kPa and degrees are converted at the boundary (:func:`joint_geometry`).

Conventions (project-wide): a positive joint angle bends the child link toward the TOP face, which
is what inflating the top pouch (pouch 0) does; the bottom pouch (pouch 1) drives negative angles.
Every per-pouch function here works in that pouch's own frame: ``phi >= 0`` is the bend toward the
pouch's face (the pouch on the concave side), so the joint angle is ``+phi`` for the top pouch and
``-phi`` for the bottom one.

One module per concern, each importable on its own:

- :mod:`~laminate.joint_physics.units`: unit conversions (psi, kPa, mm, N mm);
- :mod:`~laminate.joint_physics.pouch`: the pouch alone (chord, volume, tension);
- :mod:`~laminate.joint_physics.hinge`: where the hinge axis sits, the pouch on its joint
  (:class:`PouchGeometry`), chord and moment arm as the joint bends;
- :mod:`~laminate.joint_physics.limits`: stroke, collision and fold-flat angle limits;
- :mod:`~laminate.joint_physics.torque`: torque curve with the flat clamp, blocked and peak
  torque, the work-equivalent stiffness;
- :mod:`~laminate.joint_physics.lumped`: a design's joint, its forward analysis and the lumped
  parameters the simulators take;
- :mod:`~laminate.joint_physics.inverse`: pouch and gap for an angle range and a torque;
- :mod:`~laminate.joint_physics.roots`: the forward model's root find and peak search.

The forward model (everything but ``inverse``) needs no scipy: its root finds are Newton steps on
derivatives the model has (:mod:`~laminate.joint_physics.roots`), so ``laminate check`` and
``laminate build`` never import scipy.optimize (~0.2 s). The inverse design imports scipy's
optimisers inside the functions that need them.
"""

from laminate.joint_physics.hinge import (
    DEFAULT_HINGE_AXIS,
    HingeAxis,
    PouchGeometry,
    half_angle_at,
    joint_chord_m,
    moment_arm_m,
    pouch_offsets_m,
    volume_at_m3,
)
from laminate.joint_physics.inverse import (
    DEFAULT_MAX_POUCH_LENGTH_MM,
    DEFAULT_SEAL_MARGIN_MM,
    MIN_GAP_MM,
    MIN_POUCH_INTERIOR_MM,
    PROPOSAL_STEP_MM,
    SPEC_MAX_GAP_MM,
    SPEC_MAX_POUCH_MM,
    JointProposal,
    JointTargets,
    TargetName,
    propose_joint,
    spec_upper_bound,
)
from laminate.joint_physics.limits import (
    FOLD_FLAT_RAD,
    AngleLimits,
    LimitName,
    angle_limits,
    collision_limit_rad,
    stroke_limit_rad,
)
from laminate.joint_physics.lumped import (
    DEFAULT_DAMPING_NMS_PER_RAD_PSI,
    JointAnalysis,
    JointGeometry,
    LumpedParameters,
    Side,
    SideAnalysis,
    Source,
    analyse_joint,
    joint_geometry,
    lumped_parameters,
)
from laminate.joint_physics.pouch import (
    MAX_CONTRACTION,
    half_angle_for_ratio,
    pouch_chord_m,
    pouch_tension_n,
    pouch_volume_m3,
)
from laminate.joint_physics.torque import (
    FLAT_CLAMP_CONTRACTION,
    blocked_torque_nm,
    flat_clamp_half_angle_rad,
    joint_torque_curve,
    peak_torque_nm,
    pouch_torque_nm,
    stiffness_coefficient_m3,
    torque_per_pascal_m3,
)
from laminate.joint_physics.units import M_PER_MM, NMM_PER_NM, PA_PER_KPA, PA_PER_PSI

__all__ = [
    "DEFAULT_DAMPING_NMS_PER_RAD_PSI", "DEFAULT_HINGE_AXIS", "DEFAULT_MAX_POUCH_LENGTH_MM",
    "DEFAULT_SEAL_MARGIN_MM", "FLAT_CLAMP_CONTRACTION", "FOLD_FLAT_RAD", "MAX_CONTRACTION", "MIN_GAP_MM",
    "MIN_POUCH_INTERIOR_MM", "M_PER_MM", "NMM_PER_NM", "PA_PER_KPA", "PA_PER_PSI", "PROPOSAL_STEP_MM",
    "SPEC_MAX_GAP_MM", "SPEC_MAX_POUCH_MM",
    "AngleLimits", "HingeAxis", "JointAnalysis", "JointGeometry", "JointProposal", "JointTargets",
    "LimitName", "LumpedParameters", "PouchGeometry", "Side", "SideAnalysis", "Source", "TargetName",
    "analyse_joint", "angle_limits", "blocked_torque_nm", "collision_limit_rad", "flat_clamp_half_angle_rad",
    "half_angle_at", "half_angle_for_ratio", "joint_chord_m", "joint_geometry", "joint_torque_curve",
    "lumped_parameters", "moment_arm_m", "peak_torque_nm", "pouch_chord_m", "pouch_offsets_m",
    "pouch_tension_n", "pouch_torque_nm", "pouch_volume_m3", "propose_joint", "spec_upper_bound",
    "stiffness_coefficient_m3", "stroke_limit_rad", "torque_per_pascal_m3", "volume_at_m3",
]
