"""Generated designs for tests and benchmarks: straight chains of any number of joints.

Each joint must hold its pouch and sensor plus a lane for every channel passing through it to
pouches further out, and the base must hold a port per pouch and face; so the links widen with the
joint count and the base lengthens. Joint axes alternate between across the chain and oblique,
so every generated chain also exercises non-perpendicular axes.
"""

from __future__ import annotations

from typing import Any

from laminate.design.spec import Channels, Design, Ports, design_from_data

POUCH_LENGTH_MM = 8.0
POUCH_WIDTH_MM = 9.0
GAP_MM = 1.0
LINK_LENGTH_MM = 30.0
# An oblique axis runs width/tan(70 deg) = 0.36 x width along the link: keep links longer.
OBLIQUE_LENGTH_PER_WIDTH = 0.5
# Room along each axis for pouch, seals, sensor, spacing and edge bonds, before any lanes.
JOINT_BASE_WIDTH_MM = 30.0
OBLIQUE_AXIS_DEG = 70.0
# A tree's hub reaches this far past the stem's edges before each arm's first joint, mm.
HUB_MARGIN_MM = 12.0


def chain_data(n_joints: int, oblique: bool = True, **overrides: Any) -> dict[str, Any]:
    """The YAML data of a straight chain of ``n_joints`` joints."""
    pitch = Channels().width_mm + Channels().min_bond_mm
    ports = Ports()
    # the base's back edge holds a mouth per pouch and face, the two faces' mouths alternating a
    # tube and its clearance apart (barb pads need less)
    pad = max(2.0 * ports.default_face_spacing_mm,
              ports.tube_od_mm + 2 * ports.pad_margin_mm + Channels().min_bond_mm)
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


def varied_chain_data(n_joints: int, axes_deg: dict[int, float] | None = None,
                      headings_deg: dict[int, float] | None = None, name: str | None = None) -> dict[str, Any]:
    """A straight chain of :func:`chain_data` with joint axes and link headings changed: link ``i``
    (0-based) turns by ``headings_deg[i]`` at its joint, whose axis is ``axes_deg[i]`` from the
    incoming link (a joint given no axis keeps the default: across the chain, or across the bisector
    where the chain turns). For controllers tried on designs nobody tuned for."""
    data = chain_data(n_joints, oblique=False)
    links = data["linkage"]["chain"]["links"]
    for i, heading in (headings_deg or {}).items():
        links[i]["heading_deg"] = heading
    for i, axis in (axes_deg or {}).items():
        links[i]["joint"]["axis_deg"] = axis
    data["name"] = name or f"varied_chain_{n_joints}"
    return data


def tree_data(arm_joints: tuple[int, int] = (2, 3), arm_link_mm: float = 32.0) -> dict[str, Any]:
    """A tree in outline form: a stem from the base across one joint to a hub, and two arms from
    the hub (one along +y, one along -y) of ``arm_joints`` joints each, every axis across its arm;
    1 + sum(arm_joints) joints in all."""
    n = 1 + sum(arm_joints)
    pitch = Channels().width_mm + Channels().min_bond_mm
    width = JOINT_BASE_WIDTH_MM + n * pitch * 1.1
    stem = 40.0 + n * pitch
    x0, x1 = stem, stem + width
    reach = [width / 2 + HUB_MARGIN_MM + arm_link_mm * k for k in arm_joints]
    points = [[0.0, -width / 2], [x0, -width / 2], [x0, -reach[1]], [x1, -reach[1]], [x1, reach[0]], [x0, reach[0]],
              [x0, width / 2], [0.0, width / 2]]

    def joint(name: str, a: list[float], b: list[float]) -> dict[str, Any]:
        return {"name": name, "gap_mm": GAP_MM, "pouch": {"length_mm": POUCH_LENGTH_MM, "width_mm": POUCH_WIDTH_MM},
                "axis": {"from_mm": a, "to_mm": b}}

    joints = [joint("j0", [stem * 0.75, -width / 2], [stem * 0.75, width / 2])]
    links = [{"name": "base", "at_mm": [5.0, 0.0]}, {"name": "hub", "at_mm": [(x0 + x1) / 2, 0.0]}]
    for sign, count in ((1.0, arm_joints[0]), (-1.0, arm_joints[1])):
        tag = "u" if sign > 0 else "d"
        for k in range(count):
            y = sign * (width / 2 + HUB_MARGIN_MM + arm_link_mm * k)
            joints.append(joint(f"j{tag}{k + 1}", [x0, y], [x1, y]))
            links.append({"name": f"{tag}{k + 1}", "at_mm": [(x0 + x1) / 2, y + sign * arm_link_mm / 2]})
    return {
        "name": f"tree_{n}",
        "description": f"generated tree of {n} joints: a stem and two arms",
        "linkage": {"outline": {"points_mm": points, "links": links, "base": "base", "joints": joints}},
    }


def control_chain_data(n_joints: int) -> dict[str, Any]:
    """A chain nobody tuned a controller for: two joints with parallel axes (a planar arm, whose tip
    can trace a circle), or from three joints on every other axis oblique (70 deg) and the chain
    turning -25 deg at its second joint and +35 deg at its third."""
    if n_joints < 3:
        return chain_data(n_joints, oblique=False)
    axes = dict.fromkeys(range(1, n_joints, 2), OBLIQUE_AXIS_DEG)
    headings = {i: h for i, h in ((1, -25.0), (2, 35.0)) if i < n_joints}
    return varied_chain_data(n_joints, axes, headings, name=f"control_chain_{n_joints}")


def hardware_data(joint_names: list[str], board: str = "arduino_mega", reference: bool = True,
                  sampling_interval_ms: int | None = None) -> dict[str, Any]:
    """A ``hardware:`` section wiring ``joint_names`` in order: per joint two angle and two pressure
    inputs (and a reference) on consecutive analog inputs, two pumps on consecutive PWM pins the
    host can address; the shortest sampling interval the link carries, unless given."""
    from laminate.design.hardware import ANALOG_MESSAGE_BYTES, ANALOG_MESSAGE_MAX_PIN, BITS_PER_BYTE_ON_WIRE, BOARDS, FIRMATA_BAUD

    pins = BOARDS[board]
    pwm = sorted(p for p in pins.pwm if p <= ANALOG_MESSAGE_MAX_PIN)
    per_joint = 5 if reference else 4
    if len(joint_names) * per_joint > pins.analog_count or 2 * len(joint_names) > len(pwm):
        raise ValueError(f"the {board} cannot wire {len(joint_names)} joints ({per_joint} analog inputs and 2 PWM pins each)")
    joints = {}
    for i, name in enumerate(joint_names):
        a = [f"A{per_joint * i + k}" for k in range(per_joint)]
        wiring: dict[str, Any] = {"angle_pins": a[:2], "pressure_pins": a[2:4], "pump_pins": pwm[2 * i:2 * i + 2]}
        if reference:
            wiring["reference"] = {"pin": a[4]}
        joints[name] = wiring
    burst_ms = len(joint_names) * per_joint * ANALOG_MESSAGE_BYTES * BITS_PER_BYTE_ON_WIRE / FIRMATA_BAUD * 1e3
    interval = sampling_interval_ms if sampling_interval_ms is not None else int(burst_ms) + 1
    return {"board": board, "sampling_interval_ms": interval, "joints": joints}
