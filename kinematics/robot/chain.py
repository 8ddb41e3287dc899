"""The equivalent robot: a Pinocchio model built from the laminate's own geometry.

A pouch-motor laminate is kinematically a tree of rigid links joined by revolute joints whose axes
lie in the fabrication plane (thesis section 1.3, Fig. 1 c-f and Fig. 4 c). :func:`build_chain`
turns the flat linkage of :func:`laminate.layout.build.build_laminate` into that tree:

- **World frame = fabrication frame**, SI: x, y are the design's plane axes and origin (mm -> m),
  z points up out of the top face, and z = 0 is the mid-plane of the rigid (FR4) layer. The base
  link is fixed to the world (Pinocchio's ``universe`` carries its inertia).
- **Joints.** Every laminate joint is one revolute joint about the centre line of its gap
  (:attr:`FlatJoint.origin`, :attr:`FlatJoint.axis`), placed at the rigid layer's mid-plane
  (z = 0). The joint frame has x along ``FlatJoint.axis``, y along ``FlatJoint.normal`` (parent to
  child across the gap) and z up, and the joint turns about its x (``JointModelRX``). So a
  **positive angle lifts the child toward +z**, the top face, which is what inflating the top
  pouch does. (:mod:`laminate.joint_physics` puts the *physical* bending line at the opposite
  pouch film, a few tenths of a millimetre off this plane; the kinematic axis stays on the
  fabrication plane, where the thesis draws it.)
- **Links.** Each link's frame is its parent joint's frame (the base's is the world); at q = 0
  every link lies flat where it was cut. Mass, centre of mass and inertia come from the stacked
  layers (:mod:`kinematics.robot.inertia`).
- **Limits** from :func:`laminate.joint_physics.analyse_joint`: the design's identified
  ``theta_min_deg`` / ``theta_max_deg`` where given, else the pouch-geometry angle limits. Effort
  limits are the blocked torques at the rated pressure.
- **Joint order** (``q``): depth first from the base, siblings by name, which is how Pinocchio's
  URDF parser numbers them; for a serial chain, the design's order.
- **Frames**: one JOINT frame per joint, one BODY frame per link (named as in the design) and the
  end-effector point ``end_effector``: ``laminate.layout.linkage.links.end_effector`` on its link, on the
  rigid layer's mid-plane.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from kinematics.robot.inertia import M_PER_MM, Solid, link_inertias
from laminate.joint_physics import analyse_joint
from laminate.layout.layers.paths import Laminate
from laminate.layout.linkage.links import FlatJoint

END_EFFECTOR_FRAME = "end_effector"
# No source gives a joint speed limit, but URDF requires one. The fastest task in the thesis is a
# 2 Hz sinusoid (ch. 4 and 5); over a +-pi/2 range that peaks at 2*pi*2*pi/2 = 19.7 rad/s.
VELOCITY_LIMIT_RAD_S = 20.0


@dataclass(frozen=True)
class ChainJoint:
    """One revolute joint of the chain, in the fabrication frame at rest (SI)."""

    name: str
    parent: str
    child: str
    origin_m: tuple[float, float, float]
    axis: tuple[float, float, float]
    """unit vector of the rotation axis (in the plane, z = 0)"""
    lower_rad: float
    upper_rad: float
    effort_nm: float
    limit_source: str
    """``identified`` (the design's identified block), ``geometry`` (the pouch model), or
    ``min <source>, max <source>`` when the two limits come from different places"""


@dataclass(frozen=True)
class Chain:
    """A Pinocchio model of a design with the names and limits needed to use it.

    ``model`` is a ``pin.Model``; treat it as read-only (make a ``pin.Data`` per use with
    :meth:`data`). ``joints[i]`` is ``q[i]``, in radians (depth first from the base: for a serial
    chain, the design's order).
    """

    model: pin.Model
    design_name: str
    link_names: tuple[str, ...]
    """the base, then each joint's child in joint order"""
    joints: tuple[ChainJoint, ...]
    """depth first from the base (:func:`depth_first_joints`); ``joints[i]`` is ``q[i]``"""
    link_placements: dict[str, pin.SE3]
    """link frame in the world at q = 0"""
    link_inertias: dict[str, pin.Inertia]
    """each link's inertia in its own frame"""
    end_effector_link: str
    end_effector_frame: str
    _scratch: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def lower_rad(self) -> np.ndarray:
        return np.array([j.lower_rad for j in self.joints])

    @property
    def upper_rad(self) -> np.ndarray:
        return np.array([j.upper_rad for j in self.joints])

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def frame_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.model.frames)

    @property
    def link_masses_kg(self) -> dict[str, float]:
        return {name: float(inertia.mass) for name, inertia in self.link_inertias.items()}

    @property
    def total_mass_kg(self) -> float:
        return float(sum(self.link_masses_kg.values()))

    def data(self) -> pin.Data:
        """A fresh ``pin.Data`` for this model."""
        return self.model.createData()

    def scratch_data(self) -> pin.Data:
        """A ``pin.Data`` kept with the chain and reused by :mod:`kinematics.robot.kinematics`
        (making one costs ~30 ms for 100 joints); not for use from several threads at once."""
        if "data" not in self._scratch:
            self._scratch["data"] = self.model.createData()
        return self._scratch["data"]

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise KeyError(f"no frame {name!r}; frames: {', '.join(self.frame_names)}")
        return int(self.model.getFrameId(name))

    def neutral(self) -> np.ndarray:
        """The flat, as-fabricated configuration: every angle 0, rad."""
        return np.zeros(self.nq)


def _joint_placement(joint: FlatJoint) -> pin.SE3:
    """World placement of a joint frame: x along the axis, y across the gap, z up, at z = 0."""
    ax, ay = joint.axis
    nx, ny = joint.normal
    rotation = np.array([[ax, nx, 0.0], [ay, ny, 0.0], [0.0, 0.0, 1.0]])
    origin = np.array([joint.origin[0] * M_PER_MM, joint.origin[1] * M_PER_MM, 0.0])
    return pin.SE3(rotation, origin)


def depth_first_joints(laminate: Laminate) -> list[FlatJoint]:
    """The joints depth first from the base, siblings by name: the order in which Pinocchio's
    URDF parser numbers them (urdfdom keeps joints in a name-sorted map), so the direct and the
    URDF model share ``q``. A serial chain keeps its design order."""
    linkage = laminate.linkage
    order: list[FlatJoint] = []

    def visit(link: str) -> None:
        for joint in sorted(linkage.children(link), key=lambda j: j.name):
            order.append(joint)
            visit(joint.child)

    visit(linkage.base)
    return order


def end_effector_frame_name(laminate: Laminate) -> str:
    """``end_effector``, with underscores added if a link or joint already has that name."""
    taken = {link.name for link in laminate.linkage.links} | {j.name for j in laminate.linkage.joints}
    name = END_EFFECTOR_FRAME
    while name in taken:
        name += "_"
    return name


def build_chain(laminate: Laminate, solids: dict[str, tuple[Solid, ...]] | None = None) -> Chain:
    """The Pinocchio model of ``laminate`` (see the module docstring for every convention), its
    inertias from ``solids`` (:func:`~kinematics.robot.inertia.link_solids`, made here when not given)."""
    design = laminate.design
    linkage = laminate.linkage
    world_inertias = link_inertias(laminate, solids)

    model = pin.Model()
    model.name = design.name
    placements: dict[str, pin.SE3] = {linkage.base: pin.SE3.Identity()}
    joint_ids: dict[str, int] = {linkage.base: 0}  # link -> the joint that moves it
    body_frames: dict[str, int] = {}
    base_inertia = world_inertias[linkage.base]
    model.appendBodyToJoint(0, base_inertia, pin.SE3.Identity())
    body_frames[linkage.base] = model.addBodyFrame(linkage.base, 0, pin.SE3.Identity(), 0)

    joints: list[ChainJoint] = []
    for joint in depth_first_joints(laminate):
        analysis = analyse_joint(design, joint.spec)
        lower, upper = analysis.lumped.theta_min_rad, analysis.lumped.theta_max_rad
        sources = (analysis.lumped.sources["theta_min_rad"], analysis.lumped.sources["theta_max_rad"])
        source = sources[0] if sources[0] == sources[1] else f"min {sources[0]}, max {sources[1]}"
        effort = max(analysis.top.blocked_torque_nm, analysis.bottom.blocked_torque_nm)
        world = _joint_placement(joint)
        parent_world = placements[joint.parent]
        jid = model.addJoint(
            joint_ids[joint.parent],
            pin.JointModelRX(),
            parent_world.actInv(world),
            joint.name,
            np.array([effort]),
            np.array([VELOCITY_LIMIT_RAD_S]),
            np.array([lower]),
            np.array([upper]),
        )
        joint_frame = model.addJointFrame(jid, body_frames[joint.parent])
        inertia_local = world_inertias[joint.child].se3ActionInverse(world)
        model.appendBodyToJoint(jid, inertia_local, pin.SE3.Identity())
        body_frames[joint.child] = model.addBodyFrame(joint.child, jid, pin.SE3.Identity(), joint_frame)
        placements[joint.child] = world
        joint_ids[joint.child] = jid
        origin = world.translation
        joints.append(ChainJoint(
            joint.name, joint.parent, joint.child,
            (float(origin[0]), float(origin[1]), float(origin[2])),
            (float(joint.axis[0]), float(joint.axis[1]), 0.0),
            float(lower), float(upper), float(effort), source,
        ))

    ee_link = linkage.end_effector_link
    ee_world = np.array([linkage.end_effector[0] * M_PER_MM, linkage.end_effector[1] * M_PER_MM, 0.0])
    ee_local = placements[ee_link].actInv(pin.SE3(np.eye(3), ee_world))
    ee_name = end_effector_frame_name(laminate)
    model.addFrame(pin.Frame(ee_name, joint_ids[ee_link], body_frames[ee_link], ee_local, pin.FrameType.OP_FRAME))

    local_inertias = {
        name: world_inertias[name].se3ActionInverse(placements[name]) for name in placements
    }
    return Chain(
        model=model,
        design_name=design.name,
        link_names=(linkage.base,) + tuple(j.child for j in joints),
        joints=tuple(joints),
        link_placements=placements,
        link_inertias=local_inertias,
        end_effector_link=ee_link,
        end_effector_frame=ee_name,
    )
