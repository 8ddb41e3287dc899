"""MJCF of the equivalent robot with its pouches as actuators: ``OUT/robot/robot.xml``, beside the
URDF and drawing on its meshes (``meshes/<link>.stl``). Written as text: building needs no MuJoCo.

The bodies, frames, meshes and inertias are the URDF's (:mod:`kinematics.robot.urdf`): the base is
a body with no joint (welded to the world), each joint a ``hinge`` about its frame's x axis in its
child link's body, placed relative to the parent link; the end effector is a site. What the chain
simulator adds (:class:`kinematics.robot.joint_dynamics.RobotDynamics`) goes where MuJoCo has it:

- **Pouches.** Each pouch is a ``general`` actuator ``<joint>_top`` / ``<joint>_bottom`` on its
  joint whose control is the pouch pressure in psi, the model's unit: the torque of docs/model.md
  (1)-(5), ``P (c_k (rest - theta) - c_b theta')``, is exactly MuJoCo's affine gain
  ``gainprm = (c_k rest, -c_k, -c_b)`` times the control (``rest`` = ``theta_max`` for the top
  pouch, ``theta_min`` for the bottom one), with no bias. ``ctrlrange`` is 0 to the pressure the
  pouch's pump-channel sustains (DC gain x 12 V).
- **Hinge.** The film hinge's spring (``stiffness``, resting at the flat ``springref`` 0) and
  damping (``damping``), the joint's passive terms in MuJoCo as in the simulator.
- **Identified inertia.** ``armature``: what an identified ``inertia_kg_m2`` adds to ``M_ii``, as
  the simulator carries it (:func:`kinematics.plant.constants.with_identified_inertia`).
- **End stops.** The simulator's stop beyond a limit is a penalty spring-damper, torque
  ``-K r - B r'`` on the penetration ``r``. MuJoCo's limit is a soft constraint whose force is
  ``f = d (a_ref - a0) / (d A + (1 - d) Ahat)`` with ``a_ref = -b r' - k d r``, ``a0`` the
  acceleration the other forces give, ``A`` the joint's inverse inertia ``(M^-1)_ii`` now and
  ``Ahat`` the same at the flat configuration (MuJoCo's ``dof_invweight0``). With a negative
  ``solreflimit = (-K Ahat, -B Ahat)`` (``k = K Ahat / d^2``, ``b = B Ahat / d``) and a constant
  impedance ``d`` (``solimplimit = (d, d, ...)``) this is ``f = -K r - B r' - d M_eff a0`` where
  ``A = Ahat`` (always, for one joint); elsewhere ``K`` and ``B`` are scaled by
  ``1 / (1 + d (A/Ahat - 1))``. Taking ``d`` at MuJoCo's least, :data:`STOP_IMPEDANCE` = 1e-4,
  makes both differences 1e-4 of the forces. The one difference left: MuJoCo's limit only
  pushes, where the penalty's damper also pulls as the joint leaves the stop.
- **Gravity, step.** ``<option gravity>`` the mounting's (``hardware.gravity_direction``);
  ``timestep`` the simulator's plant step divided until every joint is stepped accurately
  (:func:`timestep_s`); :data:`INTEGRATOR` ``RK4``. MuJoCo's integrators are explicit in the
  springs, which the simulator's step is implicit in: the step is set by the stiffest joint.
- The links do not collide with each other (``contype = conaffinity = 0``): the simulator has no
  contact but the end stops. A ``<keyframe>`` ``flat`` holds the as-fabricated configuration.

Deterministic text: bodies depth first in the chain's joint order (which is MuJoCo's ``qpos``
order), floats as :func:`kinematics.robot.urdf.fmt`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from kinematics.robot.chain import Chain
from kinematics.robot.joint_dynamics import JointDynamics, Pouch, RobotDynamics
from kinematics.robot.meshes import LinkMesh
from kinematics.robot.urdf import MESH_DIR, ROBOT_DIR, fmt, link_colours, quoteattr, rgba
from laminate.design.provenance import stamp_line
from laminate.layout.layers.paths import Laminate

MJCF_NAME = "robot.xml"
# MuJoCo's smallest constraint impedance (mjMINIMP): the soft limit is then the penalty stop to
# 1e-4 (module docstring).
STOP_IMPEDANCE = 1e-4
# The MJCF's integrator: RK4, fourth order, explicit. A pouch joint can be barely damped, where
# semi-implicit Euler's first-order error in the damping shows: on the identified single joint at
# 1 ms it is 0.27 deg RMS over a 2 s open-loop step, RK4 1e-5 deg (against the exact solution).
INTEGRATOR = "RK4"
# RK4 is stable for h |lambda| up to 2.8 on a joint's poles lambda; 0.5 keeps its per-step errors
# (period (h omega)^4 / 120, amplitude (h omega)^6 / 144) under 1e-3 at the stiffest joint with
# both pouches at their most and the joint on its stop.
MAX_STEP_POLE = 0.5
# A lightly damped joint (damping ratio zeta) rings for about 1 / zeta radians of its motion, over
# which the period error adds up to (h omega)^4 / (120 zeta): kept within 0.002 rad (0.1 deg).
MAX_RING_DOWN_PHASE_RAD = 0.002


def inverse_weights(chain: Chain, dynamics: RobotDynamics) -> np.ndarray:
    """``(M^-1)_ii`` at the flat configuration with the armatures, 1/(kg m^2): MuJoCo's
    ``dof_invweight0``, which its soft limits are scaled by."""
    model = chain.model.copy()
    model.armature = np.array([j.armature_kg_m2 for j in dynamics.joints])
    mass = pin.crba(model, model.createData(), chain.neutral())
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
    return np.diag(np.linalg.inv(mass)).copy()


def _largest_step_s(joint: JointDynamics, weight: float) -> float:
    """The largest step that keeps ``joint`` (inverse inertia ``weight``) within
    :data:`MAX_STEP_POLE` on its stop and :data:`MAX_RING_DOWN_PHASE_RAD` off it, s."""
    top, bottom = joint.top, joint.bottom
    k = top.c_k_nm_per_rad_psi * top.p_max_psi + bottom.c_k_nm_per_rad_psi * bottom.p_max_psi + joint.hinge_stiffness_nm_per_rad
    b = top.c_b_nms_per_rad_psi * top.p_max_psi + bottom.c_b_nms_per_rad_psi * bottom.p_max_psi + joint.hinge_damping_nms_per_rad
    poles = np.roots([1.0, (b + joint.stop_damping_nms_per_rad) * weight, (k + joint.stop_stiffness_nm_per_rad) * weight])
    on_stop = MAX_STEP_POLE / float(np.abs(poles).max())
    omega = math.sqrt(k * weight)
    zeta = b * weight / (2.0 * omega)
    return on_stop if zeta >= 1.0 else min(on_stop, (120.0 * zeta * MAX_RING_DOWN_PHASE_RAD) ** 0.25 / omega)


def timestep_s(chain: Chain, dynamics: RobotDynamics) -> float:
    """The MJCF's step, s: the simulator's plant step divided by the least whole number that
    brings it within every joint's largest step (:func:`_largest_step_s`, at the pumps' most)."""
    weights = inverse_weights(chain, dynamics)
    largest = min((_largest_step_s(j, float(w)) for j, w in zip(dynamics.joints, weights, strict=True)), default=math.inf)
    return dynamics.plant_step_s / max(1, math.ceil(dynamics.plant_step_s / largest))


def _vec(values: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(fmt(v) for v in values)


def _pose(placement: pin.SE3) -> str:
    x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
    return f'pos="{_vec(placement.translation)}" quat="{_vec((w, x, y, z))}"'


def _inertial(inertia: pin.Inertia, indent: str) -> str:
    i = inertia.inertia
    full = (i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])
    return f'{indent}<inertial pos="{_vec(inertia.lever)}" mass="{fmt(inertia.mass)}" fullinertia="{_vec(full)}"/>'


def _joint(chain: Chain, index: int, joint: JointDynamics, weight: float, indent: str) -> str:
    spec = chain.joints[index]
    solref = (-joint.stop_stiffness_nm_per_rad * weight, -joint.stop_damping_nms_per_rad * weight)
    return (f'{indent}<joint name={quoteattr(spec.name)} type="hinge" axis="1 0 0" limited="true" '
            f'range="{fmt(spec.lower_rad)} {fmt(spec.upper_rad)}" stiffness="{fmt(joint.hinge_stiffness_nm_per_rad)}" '
            f'springref="0" damping="{fmt(joint.hinge_damping_nms_per_rad)}" armature="{fmt(joint.armature_kg_m2)}" '
            f'solreflimit="{_vec(solref)}" solimplimit="{fmt(STOP_IMPEDANCE)} {fmt(STOP_IMPEDANCE)} 0.001 0.5 2"/>')


def _bodies(chain: Chain, link: str, dynamics: RobotDynamics, weights: np.ndarray, depth: int) -> list[str]:
    """The lines of ``link``'s body content and, nested, its children's bodies."""
    model = chain.model
    indent = "  " * (depth + 1)
    lines = [_inertial(chain.link_inertias[link], indent),
             f'{indent}<geom type="mesh" mesh={quoteattr(link)} material={quoteattr("laminate_" + link)}/>']
    if link == chain.end_effector_link:
        frame = model.frames[chain.frame_id(chain.end_effector_frame)]
        lines.append(f"{indent}<site name={quoteattr(chain.end_effector_frame)} {_pose(frame.placement)}/>")
    for i, joint in enumerate(chain.joints):
        if joint.parent != link:
            continue
        placement = model.jointPlacements[model.getJointId(joint.name)]
        lines.append(f"{indent}<body name={quoteattr(joint.child)} {_pose(placement)}>")
        lines.append(_joint(chain, i, dynamics.joints[i], float(weights[i]), indent + "  "))
        lines += _bodies(chain, joint.child, dynamics, weights, depth + 1)
        lines.append(f"{indent}</body>")
    return lines


def _actuator(joint: str, side: str, pouch: Pouch) -> str:
    gain = (pouch.c_k_nm_per_rad_psi * pouch.rest_rad, -pouch.c_k_nm_per_rad_psi, -pouch.c_b_nms_per_rad_psi)
    return (f'    <general name={quoteattr(f"{joint}_{side}")} joint={quoteattr(joint)} gaintype="affine" '
            f'gainprm="{_vec(gain)}" biastype="none" ctrllimited="true" ctrlrange="0 {fmt(pouch.p_max_psi)}"/>')


def mjcf_text(chain: Chain, colours: dict[str, str], dynamics: RobotDynamics, comment: str = "") -> str:
    """The MJCF document of ``chain`` with ``dynamics`` (one entry per joint, in chain order)."""
    if tuple(j.name for j in dynamics.joints) != chain.joint_names:
        raise ValueError("the dynamics must list the chain's joints in its order")
    weights = inverse_weights(chain, dynamics)
    n = chain.nq
    lines = [f"<mujoco model={quoteattr(chain.design_name)}>"]
    if comment:
        lines.append(f"  <!-- {comment.replace('--', '- -')} -->")
    lines += [
        f'  <compiler angle="radian" meshdir="{MESH_DIR}" inertiafromgeom="false" autolimits="true"/>',
        f"  <!-- gravity: {dynamics.gravity_from.replace('--', '- -')} -->",
        f'  <option timestep="{fmt(timestep_s(chain, dynamics))}" gravity="{_vec(dynamics.gravity_m_s2)}" '
        f'integrator="{INTEGRATOR}"/>',
        '  <default><geom contype="0" conaffinity="0"/></default>',
        "  <asset>",
    ]
    for link in chain.link_names:
        lines.append(f"    <mesh name={quoteattr(link)} file={quoteattr(link + '.stl')}/>")
    for link in chain.link_names:
        lines.append(f'    <material name={quoteattr("laminate_" + link)} rgba="{rgba(colours[link])}"/>')
    lines += ["  </asset>", "  <worldbody>", f'    <body name={quoteattr(chain.link_names[0])} pos="0 0 0">']
    lines += _bodies(chain, chain.link_names[0], dynamics, weights, 2)
    lines += ["    </body>", "  </worldbody>", "  <actuator>"]
    for joint in dynamics.joints:
        lines += [_actuator(joint.name, "top", joint.top), _actuator(joint.name, "bottom", joint.bottom)]
    lines += [
        "  </actuator>",
        "  <keyframe>",
        f'    <key name="flat" qpos="{_vec((0.0,) * n)}" qvel="{_vec((0.0,) * n)}" ctrl="{_vec((0.0,) * (2 * n))}"/>',
        "  </keyframe>",
        "</mujoco>",
        "",
    ]
    return "\n".join(lines)


def write_mjcf(laminate: Laminate, folder: Path, chain: Chain, meshes: dict[str, tuple[LinkMesh, ...]],
               dynamics: RobotDynamics) -> Path:
    """Build step: ``OUT/robot/robot.xml`` beside the URDF (whose meshes it uses); its path."""
    path = Path(folder) / ROBOT_DIR / MJCF_NAME
    path.parent.mkdir(parents=True, exist_ok=True)
    bodies = {link: tuple(p for p in pieces if p.role != "lens") for link, pieces in meshes.items()}
    comment = (f"{stamp_line(laminate.design)}; SI units, world = fabrication frame (z = 0 at the rigid layer's mid-plane); "
               "actuator controls are pouch pressures in psi")
    path.write_text(mjcf_text(chain, link_colours(bodies), dynamics, comment), encoding="utf-8")
    return path
