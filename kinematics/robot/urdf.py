"""URDF of the equivalent robot: ``OUT/robot/robot.urdf`` with one STL per link in
``OUT/robot/meshes/<link>.stl`` (binary, metres, in the link frame).

The URDF mirrors :func:`kinematics.robot.chain.build_chain` exactly: the base link is the root (fixed to
the world by being the root), each joint is ``revolute`` about its frame's x axis with the joint
frame's placement relative to the parent link, each link's ``inertial`` is its COM and inertia in
its own frame, and the end effector is a massless link on a ``fixed`` joint. Loading the file with
``pinocchio.buildModelFromUrdf`` gives the same kinematics and dynamics as the direct model.

The text is deterministic: links and joints in the chain's order, floats written as the shortest
string that reads back to the same double (Python's ``repr``), no timestamps.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from html import escape
from pathlib import Path

import numpy as np
import pinocchio as pin

from kinematics.robot.chain import Chain, build_chain
from kinematics.robot.joint_dynamics import RobotDynamics
from kinematics.robot.meshes import LinkMesh, link_body_mesh, link_meshes
from laminate.design.provenance import stamp_line
from laminate.layout.layers.paths import Laminate

ROBOT_DIR = "robot"
URDF_NAME = "robot.urdf"
MESH_DIR = "meshes"


def fmt(x: float) -> str:
    """A float as the shortest text that reads back to the same double; never ``-0``."""
    x = float(x)
    if x == 0.0:
        return "0"
    if not math.isfinite(x):
        raise ValueError(f"cannot write {x} to a URDF")
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text


def quoteattr(text: str) -> str:
    """``text`` as a double-quoted XML attribute value (xml.sax.saxutils.quoteattr pulls in
    urllib.request and ssl: ~10 ms of imports for this)."""
    return '"' + escape(text, quote=True) + '"'


def _vec(values: Iterable[float]) -> str:
    return " ".join(fmt(v) for v in values)


def _rpy(rotation: np.ndarray) -> np.ndarray:
    return pin.rpy.matrixToRpy(rotation)


def _origin(placement: pin.SE3) -> str:
    return f'<origin xyz="{_vec(placement.translation)}" rpy="{_vec(_rpy(placement.rotation))}"/>'


def rgba(colour: str, opacity: float = 1.0) -> str:
    """``#rrggbb`` and an opacity as the four numbers of a URDF or MJCF ``rgba``."""
    r, g, b = (int(colour[i : i + 2], 16) / 255.0 for i in (1, 3, 5))
    return _vec((round(r, 6), round(g, 6), round(b, 6), opacity))


def _inertial(inertia: pin.Inertia) -> list[str]:
    i = inertia.inertia
    return [
        "    <inertial>",
        f'      <origin xyz="{_vec(inertia.lever)}" rpy="0 0 0"/>',
        f'      <mass value="{fmt(inertia.mass)}"/>',
        f'      <inertia ixx="{fmt(i[0, 0])}" ixy="{fmt(i[0, 1])}" ixz="{fmt(i[0, 2])}" '
        f'iyy="{fmt(i[1, 1])}" iyz="{fmt(i[1, 2])}" izz="{fmt(i[2, 2])}"/>',
        "    </inertial>",
    ]


def urdf_text(chain: Chain, link_colours: dict[str, str], comment: str = "", dynamics: RobotDynamics | None = None) -> str:
    """The URDF document of ``chain``; each link's visual and collision is ``meshes/<link>.stl``.
    With ``dynamics``, each joint's ``<dynamics>`` is the film hinge's damping (no friction): the
    one term of the simulator's joint that URDF has a place for (README: what URDF cannot carry)."""
    model = chain.model
    hinges = {j.name: j for j in dynamics.joints} if dynamics is not None else {}
    lines = ['<?xml version="1.0"?>']
    if comment:
        lines.append(f"<!-- {comment.replace('--', '- -')} -->")
    lines.append(f"<robot name={quoteattr(chain.design_name)}>")
    for link in chain.link_names:
        lines.append(f"  <link name={quoteattr(link)}>")
        lines += _inertial(chain.link_inertias[link])
        mesh = f'<mesh filename="{MESH_DIR}/{link}.stl"/>'
        lines += [
            "    <visual>",
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f"      <geometry>{mesh}</geometry>",
            f'      <material name={quoteattr("laminate_" + link)}><color rgba="{rgba(link_colours[link])}"/></material>',
            "    </visual>",
            "    <collision>",
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f"      <geometry>{mesh}</geometry>",
            "    </collision>",
            "  </link>",
        ]
    for joint in chain.joints:
        jid = model.getJointId(joint.name)
        lines += [
            f'  <joint name={quoteattr(joint.name)} type="revolute">',
            f"    <parent link={quoteattr(joint.parent)}/>",
            f"    <child link={quoteattr(joint.child)}/>",
            f"    {_origin(model.jointPlacements[jid])}",
            '    <axis xyz="1 0 0"/>',
            f'    <limit lower="{fmt(joint.lower_rad)}" upper="{fmt(joint.upper_rad)}" '
            f'effort="{fmt(model.effortLimit[model.idx_vs[jid]])}" velocity="{fmt(model.velocityLimit[model.idx_vs[jid]])}"/>',
        ]
        if joint.name in hinges:
            lines.append(f'    <dynamics damping="{fmt(hinges[joint.name].hinge_damping_nms_per_rad)}" friction="0"/>')
        lines.append("  </joint>")
    ee = model.frames[chain.frame_id(chain.end_effector_frame)]
    lines += [
        f"  <link name={quoteattr(chain.end_effector_frame)}/>",
        f'  <joint name={quoteattr(chain.end_effector_frame + "_joint")} type="fixed">',
        f"    <parent link={quoteattr(chain.end_effector_link)}/>",
        f"    <child link={quoteattr(chain.end_effector_frame)}/>",
        f"    {_origin(ee.placement)}",
        "  </joint>",
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def link_colours(meshes: dict[str, tuple[LinkMesh, ...]]) -> dict[str, str]:
    """Each link's display colour (#rrggbb): its rigid piece's, else its first piece's."""
    colours = {}
    for link, pieces in meshes.items():
        rigid = [p for p in pieces if p.role == "rigid"]
        colours[link] = (rigid or list(pieces))[0].colour
    return colours


def write_urdf(laminate: Laminate, chain: Chain, folder: Path, meshes: dict[str, tuple[LinkMesh, ...]] | None = None,
               dynamics: RobotDynamics | None = None) -> Path:
    """Write ``folder/robot.urdf`` and ``folder/meshes/<link>.stl``; return the URDF's path.
    ``meshes`` are :func:`kinematics.robot.meshes.link_meshes` of the chain (made here when not given)."""
    folder = Path(folder)
    (folder / MESH_DIR).mkdir(parents=True, exist_ok=True)
    bodies = {link: tuple(p for p in all_pieces if p.role != "lens")  # the lenses are for the eye only
              for link, all_pieces in (meshes if meshes is not None else link_meshes(laminate, chain)).items()}
    for link, pieces in bodies.items():
        (folder / MESH_DIR / f"{link}.stl").write_bytes(link_body_mesh(pieces).stl_bytes())
    path = folder / URDF_NAME
    comment = f"{stamp_line(laminate.design)}; SI units, world = fabrication frame (z = 0 at the rigid layer's mid-plane)"
    path.write_text(urdf_text(chain, link_colours(bodies), comment, dynamics), encoding="utf-8")
    return path


def write_robot(laminate: Laminate, folder: Path, chain: Chain | None = None,
                meshes: dict[str, tuple[LinkMesh, ...]] | None = None, dynamics: RobotDynamics | None = None) -> None:
    """Build step: ``OUT/robot/robot.urdf`` and its meshes (of ``chain`` and ``meshes`` when given),
    each joint's ``<dynamics>`` from ``dynamics`` when given."""
    write_urdf(laminate, chain if chain is not None else build_chain(laminate), Path(folder) / ROBOT_DIR, meshes, dynamics)
