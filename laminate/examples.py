"""Generated designs for tests and benchmarks: straight chains of any number of joints.

Each joint must hold its pouch and sensor plus a lane for every channel passing through it to
pouches further out, and the base must hold one port pad per pouch; so the links widen with the
joint count and the base lengthens. Joint axes alternate between across the chain and oblique,
so every generated chain also exercises non-perpendicular axes.
"""

from __future__ import annotations

from typing import Any

from laminate.spec import Channels, Design, Ports, design_from_data

POUCH_LENGTH_MM = 8.0
POUCH_WIDTH_MM = 9.0
GAP_MM = 1.0
LINK_LENGTH_MM = 30.0
# An oblique axis runs width/tan(70 deg) = 0.36 x width along the link: keep links longer.
OBLIQUE_LENGTH_PER_WIDTH = 0.5
# Room along each axis for pouch, seals, sensor, spacing and edge bonds, before any lanes.
JOINT_BASE_WIDTH_MM = 30.0
OBLIQUE_AXIS_DEG = 70.0


def chain_data(n_joints: int, oblique: bool = True, **overrides: Any) -> dict[str, Any]:
    """The YAML data of a straight chain of ``n_joints`` joints."""
    pitch = Channels().width_mm + Channels().min_bond_mm
    pad = Ports().tube_od_mm + 2 * Ports().pad_margin_mm + Channels().min_bond_mm
    # an oblique axis is longer across the same strip; 1/sin(70 deg) < 1.07
    width = JOINT_BASE_WIDTH_MM + n_joints * pitch * 1.1
    width = max(width, n_joints * pad + 10.0)
    length = max(LINK_LENGTH_MM, OBLIQUE_LENGTH_PER_WIDTH * width + 10.0) if oblique else LINK_LENGTH_MM
    links = []
    for i in range(n_joints):
        joint: dict[str, Any] = {
            "name": f"j{i + 1}",
            "gap_mm": GAP_MM,
            "pouch": {"length_mm": POUCH_LENGTH_MM, "width_mm": POUCH_WIDTH_MM},
        }
        if oblique and i % 2 == 1:
            joint["axis_deg"] = OBLIQUE_AXIS_DEG
        links.append({"name": f"link{i + 1}", "length_mm": length, "joint": joint})
    data: dict[str, Any] = {
        "name": f"chain_{n_joints}",
        "description": f"generated straight chain of {n_joints} joints",
        "linkage": {"chain": {"base": {"name": "base", "length_mm": 40.0 + n_joints * pitch, "width_mm": width}, "links": links}},
    }
    data.update(overrides)
    return data


def chain_design(n_joints: int, oblique: bool = True, **overrides: Any) -> Design:
    """A validated straight chain of ``n_joints`` joints."""
    return design_from_data(chain_data(n_joints, oblique, **overrides), f"<chain_{n_joints}>")
