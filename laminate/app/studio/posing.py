"""What the page needs to pose the 3-D model itself: each joint's frame at rest and its axis.

A link's group in the meshcat scene is placed in its parent link's frame
(:func:`kinematics.view.viewer.scene_paths`, :func:`~kinematics.view.viewer.relative_placements`);
for a revolute joint that placement is ``M0 · Rot(axis, q)``, ``M0`` the joint's placement in its
parent at q = 0. The page multiplies the two for every slider move or frame of a played motion,
so posing costs no round trip; ``tests/test_studio_browser.py`` checks the page's matrices against
Pinocchio's forward kinematics.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from kinematics.robot.chain import Chain
from kinematics.view.viewer import scene_paths

PROBE_RAD = 0.5
"""The angle at which each joint's axis is read back from Pinocchio (any angle below pi works)."""


def joint_axis(chain: Chain, name: str, m0: pin.SE3, q_index: int) -> np.ndarray:
    """Unit axis (in the joint's frame) of the revolute joint ``name``: the rotation between its
    placement at rest and at :data:`PROBE_RAD`."""
    q = chain.neutral().copy()
    q[q_index] += PROBE_RAD
    data = chain.scratch_data()
    pin.forwardKinematics(chain.model, data, q)
    turned = data.liMi[chain.model.getJointId(name)]
    return np.asarray(pin.log3(m0.rotation.T @ turned.rotation)) / PROBE_RAD


def pose_data(chain: Chain) -> list[dict[str, Any]]:
    """One entry per joint, in q order: its name, the scene path of the group it moves, its limits
    (rad and deg), ``m0`` (4 x 4, rows) and ``axis``."""
    model = chain.model
    data = chain.scratch_data()
    pin.forwardKinematics(model, data, chain.neutral())
    paths = scene_paths(chain)
    out = []
    for joint in chain.joints:
        jid = model.getJointId(joint.name)
        m0 = pin.SE3(data.liMi[jid])
        q_index = int(model.joints[jid].idx_q)
        out.append({
            "name": joint.name, "path": paths[joint.child], "q_index": q_index,
            "lower_rad": joint.lower_rad, "upper_rad": joint.upper_rad,
            "lower_deg": math.degrees(joint.lower_rad), "upper_deg": math.degrees(joint.upper_rad),
            "m0": m0.homogeneous.tolist(), "axis": joint_axis(chain, joint.name, m0, q_index).tolist(),
        })
    return out
