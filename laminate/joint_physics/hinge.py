"""Hinge kinematics: where the hinge axis sits in the stack, and the distance between a pouch's
bonded ends as the joint bends, for a pin hinge and an arc flexure (docs/model.md §6). SI units.

Hinge axis (the model's ``h``, :data:`DEFAULT_HINGE_AXIS`). The FR4 is cut right through at the
gap; the only things bridging it are the two pouch layers (transfer adhesive carries no load). The
films are inextensible in tension and buckle freely in compression, so when the joint bends toward
one face the film on the *other* face is the tension member the links turn about. The default
``"opposite_pouch"`` therefore puts the hinge axis at the mid-plane of the opposite pouch layer and
``h`` is the distance between the two pouch layers' mid-planes (the same for both sides, whatever
the stack). This is also the only choice consistent with the model itself: with the axis anywhere
else, the opposite (convex-side) pouch would have to stretch (``c2 > l``) for the joint to move at
all. ``"rigid_midplane"`` (axis at the mid-plane of the rigid layer, ``h`` = half the rigid layer
plus the layers up to the pouch plus half the pouch layer) is kept as a named alternative; it gives
half the offset for the thesis stack, so more stroke and less torque near flat. The pouch plane is
the mid-plane of its pouch layer: the two plies are sealed together at the bonded ends, so that is
where the tension acts. The gap-collision limit uses the same ``h`` (the solid laminate at the gap
edge reaches up to about the pouch plane), as docs/model.md §6 does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from laminate.joint_physics.pouch import dsinc, half_angle_for_ratio, pouch_volume_m3, sinc
from laminate.joint_physics.units import M_PER_MM

if TYPE_CHECKING:
    from laminate.design.spec import JointModel
    from laminate.design.stack import Layer

HingeAxis = Literal["opposite_pouch", "rigid_midplane"]
DEFAULT_HINGE_AXIS: HingeAxis = "opposite_pouch"
"""Where the hinge axis sits in the stack; see the module docstring for why."""


@dataclass(frozen=True)
class PouchGeometry:
    """One pouch of a joint, in its own frame (``phi >= 0`` bends toward its face). SI units."""

    length_m: float
    """flat interior length across the gap (the model's ``l``, Niiyama's ``L0``), m"""
    width_m: float
    """interior width along the joint axis (Niiyama's ``D``), m"""
    gap_m: float
    """gap between the rigid links (``g``), m"""
    offset_m: float
    """pouch plane offset from the hinge axis (``h``), m"""
    model: JointModel = "pin_hinge"

    def __post_init__(self) -> None:
        if min(self.length_m, self.width_m, self.gap_m) <= 0 or self.offset_m < 0:
            raise ValueError(f"pouch geometry needs positive sizes and offset >= 0: {self}")
        if self.length_m <= self.gap_m:
            raise ValueError(
                f"pouch length {self.length_m * 1e3:g} mm must exceed the gap {self.gap_m * 1e3:g} mm: "
                "the pouch's ends are bonded to the links on either side"
            )


def joint_chord_m(pouch: PouchGeometry, phi_rad: float) -> float:
    """Distance between the pouch's bonded ends at bend ``phi`` toward its face, m.

    pin hinge:   ``l cos(phi/2) - 2h sin(phi/2)``
    arc flexure: ``2 (g/phi - h) sin(phi/2) + (l - g) cos(phi/2)`` (the gap bends as a circular arc
    of length ``g`` on the hinge plane; ``2 (g/phi) sin(phi/2)`` is written ``g sinc(phi/2)``).
    """
    l, g, h, half = pouch.length_m, pouch.gap_m, pouch.offset_m, phi_rad / 2.0
    if pouch.model == "pin_hinge":
        return l * math.cos(half) - 2.0 * h * math.sin(half)
    return g * sinc(half) - 2.0 * h * math.sin(half) + (l - g) * math.cos(half)


def moment_arm_m(pouch: PouchGeometry, phi_rad: float) -> float:
    """``r = -dc/dphi``: the moment arm of the pouch tension about the joint, m (``r(0) = h``)."""
    l, g, h, half = pouch.length_m, pouch.gap_m, pouch.offset_m, phi_rad / 2.0
    if pouch.model == "pin_hinge":
        return 0.5 * l * math.sin(half) + h * math.cos(half)
    return -0.5 * g * dsinc(half) + h * math.cos(half) + 0.5 * (l - g) * math.sin(half)


def half_angle_at(pouch: PouchGeometry, phi_rad: float) -> float:
    """The pouch's inflation half-angle ``t`` when the joint is bent by ``phi``, rad."""
    return half_angle_for_ratio(joint_chord_m(pouch, phi_rad) / pouch.length_m)


def volume_at_m3(pouch: PouchGeometry, phi_rad: float) -> float:
    """The pouch's volume when the joint is bent by ``phi``, m^3 (constant past the stroke)."""
    return pouch_volume_m3(pouch.length_m, pouch.width_m, half_angle_at(pouch, phi_rad))


def _pouch_layer_indices(layers: tuple[Layer, ...]) -> tuple[int, int, int]:
    """(top pouch, rigid, bottom pouch) indices: the pouch layers nearest the rigid layer."""
    rigid = next(i for i, layer in enumerate(layers) if layer.role == "rigid")
    top = max(i for i in range(rigid) if layers[i].role == "pouch")
    bottom = min(i for i in range(rigid + 1, len(layers)) if layers[i].role == "pouch")
    return top, rigid, bottom


def pouch_offsets_m(layers: tuple[Layer, ...], axis: HingeAxis = DEFAULT_HINGE_AXIS) -> tuple[float, float]:
    """Offsets ``h`` of the top and bottom pouch planes from the hinge axis, m.

    Layers are top to bottom; a pouch plane is its layer's mid-plane. ``opposite_pouch``: the
    distance between the two pouch mid-planes (both sides). ``rigid_midplane``: from the rigid
    layer's mid-plane to each pouch mid-plane. If a face has several pouch layers, the one nearest
    the rigid layer is the pouch.
    """
    top, rigid, bottom = _pouch_layer_indices(layers)
    t = [layer.total_thickness_mm * M_PER_MM for layer in layers]
    if axis == "opposite_pouch":
        h = t[top] / 2.0 + sum(t[top + 1 : bottom]) + t[bottom] / 2.0
        return h, h
    if axis == "rigid_midplane":
        h_top = t[rigid] / 2.0 + sum(t[top + 1 : rigid]) + t[top] / 2.0
        h_bottom = t[rigid] / 2.0 + sum(t[rigid + 1 : bottom]) + t[bottom] / 2.0
        return h_top, h_bottom
    raise ValueError(f"unknown hinge axis {axis!r}")
