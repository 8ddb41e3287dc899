"""What a port needs, from the design: its style, the pitch of a row, the mouth or pad and the
label (see :mod:`laminate.layout.lanes.ports` for where the ports go)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from laminate.design.spec import Design
from laminate.design.stack import DERIVED, LaserSetting, Material
from laminate.design.welds import bond_weld_mm

FACES = ("top", "bottom")
FACE_LETTERS = {"top": "t", "bottom": "b"}
# Port labels: seven-segment glyphs, mm. 2 mm tall strokes of 0.25 mm are legible by eye on TPU
# and wide enough that the mark pass draws two distinct edges (a kerf is ~0.1 mm).
LABEL_HEIGHT_MM = 2.0
LABEL_GLYPH_WIDTH_MM = 1.0
LABEL_STROKE_MM = 0.25
LABEL_SPACING_MM = 0.4
LABEL_GAP_MM = 0.5
"""clear space between a port and its label, mm"""
# Labels of neighbouring ports are kept this far apart across the row, mm.
LABEL_CLEARANCE_MM = 0.5
# A mouth widens from the channel at this half-angle, degrees: gentle enough that the weld
# does not crease where the tube's end presses on it.
FLARE_HALF_ANGLE_DEG = 30.0


def barb_hole_setting(material: Material) -> LaserSetting:
    """The setting the barb holes are cut with, in one ply of a pouch film: the film's own
    ``cut`` if it has one, else its ``cut_bond`` (on one ply there is nothing to bond)."""
    if "cut" in material.laser:
        return material.laser["cut"]
    base = material.laser["cut_bond"]
    return base.model_copy(update={
        "bond_width_mm": None,
        "source": f"{DERIVED} {base.source or 'the film cut_bond setting'}: one ply alone, nothing to bond (assumption)",
    })


def label_length_mm(text: str) -> float:
    return len(text) * LABEL_GLYPH_WIDTH_MM + (len(text) - 1) * LABEL_SPACING_MM


@dataclass(frozen=True)
class PortSizes:
    """What a port needs, from the design (mm)."""

    style: str
    pitch: float
    """centre to centre of neighbouring ports of one face across the row"""
    face_shift_v: float
    """edge: how far across the bottom face's mouths stand from the top's"""
    face_shift_u: float
    """barb: how far along the bottom face's row stands behind the top's"""
    mouth_open: float
    """edge: the open width a mouth must give at the edge (pi OD / 2 + margin)"""
    mouth_drawn: float
    """edge: the mouth drawn between its weld centre lines (open width + one weld)"""
    flare: float
    """edge: the length over which the channel widens into its mouth"""
    pad_radius: float
    """barb: the pad (flange + margin)"""
    hole_radius: float
    """barb: the hole in the outer ply (the barb's stem)"""
    label: float
    """the longest label's length"""


def port_sizes(design: Design, n_labels: int) -> PortSizes:
    ports = design.ports
    ch = design.channels
    w, b = ch.width_mm, ch.min_bond_mm
    weld = bond_weld_mm(design)
    label = max(label_length_mm(f"{n_labels}{letter}") for letter in FACE_LETTERS.values())
    between_labels = w + 2 * b + LABEL_HEIGHT_MM  # a label between two runs, a bond from each
    if ports.style == "edge":
        mouth_open = ports.mouth_open_mm
        mouth = mouth_open + weld
        # mouths alternate top, bottom: half a pitch apart, at least a tube and its clearance
        least = max(mouth + b, between_labels, w + b)
        pitch = _pitch(design, least, max(2.0 * ports.default_face_spacing_mm, least))
        flare = max(mouth - w, 0.0) / 2.0 / math.tan(math.radians(FLARE_HALF_ANGLE_DEG))
        return PortSizes("edge", pitch, pitch / 2.0, 0.0, mouth_open, mouth, flare, 0.0, 0.0, label)
    pad = ports.barb_flange_mm / 2.0 + ports.pad_margin_mm
    least = max(2.0 * pad + b, w + b, LABEL_HEIGHT_MM + LABEL_CLEARANCE_MM)
    pitch = _pitch(design, least, least)
    # the bottom row behind the top row's labels, no pad over another's place
    shift = max(2.0 * pad + ports.face_clearance_mm, pad + LABEL_GAP_MM + label + b + pad)
    return PortSizes("barb", pitch, 0.0, shift, 0.0, 0.0, 0.0, pad, ports.barb_od_mm / 2.0, label)


def _pitch(design: Design, least: float, default: float) -> float:
    """``ports.pitch_mm`` if set (refused below ``least``, what the welds and labels need),
    else ``default``."""
    asked = design.ports.pitch_mm
    if asked is None:
        return default
    if asked < least - 1e-9:
        raise design.error(
            f"ports.pitch_mm {asked:g} is less than the {least:.2f} mm the ports of one face need between them "
            "(each port, its welds and its label)", ("ports", "pitch_mm"),
        )
    return asked
