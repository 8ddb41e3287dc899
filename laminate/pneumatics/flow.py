"""Each pouch's pneumatic channel from the layout: the fluidic resistance ``R_f`` and compliance
``C_f`` of eqs (19)-(21) (docs/model.md §5, §8) from the routed channel and the sealed pouch.

Per pouch (joint and face):

- the routed length: the channel's centre line from where it leaves its port (the flared mouth
  or the pad, which the tube fills or which is much wider) to where it enters the pouch interior;
- the passage: the drawn width less one weld (``channels.width_mm`` less the face's
  ``bond_width_mm``), open to :data:`CHANNEL_OPEN_HEIGHT_PLIES` of the face's ply thickness;
- ``R_f``: laminar flow in a thin rectangular duct, ``12 mu L / (w h^3 (1 - 0.63 h / w))``;
- ``C_f``: the gas in the pouch (at full inflation, §6's ``V(pi/2) = D l^2 / pi`` over its sealed
  interior) and the channel, compressed isothermally at atmospheric pressure: ``V / (n p_atm)``.

SI throughout (m, m^3, Pa s, N s/m^5, m^5/N): ``R_f C_f`` is the channel's time constant, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from laminate.design.stack import Layer
from laminate.joint_physics.pouch import pouch_volume_m3
from laminate.joint_physics.units import M_PER_MM
from laminate.layout.layers.paths import Laminate, face_of_layer

# Dynamic viscosity of air at 20 C, Pa s (standard tables: 1.81e-5 at 20 C, 1.85e-5 at 25 C).
AIR_VISCOSITY_PA_S = 1.81e-5
# The absolute pressure the gas is compressed from, Pa: the standard atmosphere. At the pumps'
# 16.5 kPa the compliance is 14 % less; atmospheric is the empty pouch, where a step starts.
ATMOSPHERIC_PRESSURE_PA = 101325.0
# Polytropic exponent of the air in the pouch: 1, isothermal. The air layer between the films is
# under a millimetre thick, so it exchanges heat with them in d^2 / alpha ~ 0.5e-3^2 / 2.2e-5 =
# 10 ms, well within the channel's filling time (adiabatic, 1.4, would be 29 % stiffer).
POLYTROPIC_EXPONENT = 1.0
# The inflated passage's mean height, in thicknesses of one ply (**assumption**). The inner ply of
# a channel is bonded to the adhesive on its link, so only the outer ply bulges, by stretching: a
# membrane strip of width w clamped at its welds deflects delta = (3 P w^4 / (64 E t))^(1/3) at
# its middle, 40-70 um for a 0.6 mm passage of 45 um TPU (E 7-30 MPa) at the pumps' 16.5 kPa; the
# flow through its parabolic section is that of a slit 0.77 delta high, 30-55 um: one ply. The
# resistance goes as h^-3: the range is a factor 0.55-3.4 on it.
CHANNEL_OPEN_HEIGHT_PLIES = 1.0
# First-order correction of a rectangular duct's resistance for its aspect ratio (Bruus,
# Theoretical Microfluidics, eq 4.48: within 0.2 % of the exact series for h < w).
RECTANGULAR_DUCT_CORRECTION = 0.63
# The pouch's gas volume is taken at full inflation (half-angle pi/2, §6): the most it holds, so
# the slowest channel; flow that the pouch takes as it opens (its motion) is not in (19).
POUCH_HALF_ANGLE_RAD = math.pi / 2.0


@dataclass(frozen=True)
class PouchChannel:
    """One pouch's channel and its fluidic values."""

    joint: str
    face: str
    length_m: float
    """routed length, port to pouch interior"""
    passage_width_m: float
    """drawn width less one weld"""
    passage_height_m: float
    pouch_volume_m3: float
    channel_volume_m3: float
    resistance_ns_per_m5: float
    """R_f of (19), N s/m^5 (Pa s/m^3)"""
    compliance_m5_per_n: float
    """C_f of (19), m^5/N (m^3/Pa)"""

    @property
    def time_constant_s(self) -> float:
        """R_f C_f, s."""
        return self.resistance_ns_per_m5 * self.compliance_m5_per_n


def duct_resistance_ns_per_m5(length_m: float, width_m: float, height_m: float,
                              viscosity_pa_s: float = AIR_VISCOSITY_PA_S) -> float:
    """Laminar (Hagen-Poiseuille) resistance of a rectangular duct ``height_m <= width_m``:
    ``12 mu L / (w h^3 (1 - 0.63 h / w))``, N s/m^5."""
    if not (0.0 < height_m <= width_m):
        raise ValueError("the duct's height must be positive and at most its width")
    return 12.0 * viscosity_pa_s * length_m / (width_m * height_m**3 * (1.0 - RECTANGULAR_DUCT_CORRECTION * height_m / width_m))


def gas_compliance_m5_per_n(volume_m3: float, pressure_pa: float = ATMOSPHERIC_PRESSURE_PA,
                            exponent: float = POLYTROPIC_EXPONENT) -> float:
    """dV/dP of a gas volume held fixed, ``V / (n p)``, m^5/N."""
    return volume_m3 / (exponent * pressure_pa)


def pouch_channels(laminate: Laminate) -> dict[tuple[str, str], PouchChannel]:
    """(joint, face) -> the pouch's channel, for every channel of ``laminate`` (its face's pouch
    layer nearest the rigid layer sets the weld and the ply)."""
    design = laminate.design
    out = {}
    for channel in laminate.channels:
        layer = _pouch_layer(laminate, channel.face)
        width = (design.channels.width_mm - design.material_of(layer).weld_width_mm("bond")) * M_PER_MM
        height = min(CHANNEL_OPEN_HEIGHT_PLIES * layer.thickness_mm * M_PER_MM, width)
        interior = laminate.layouts[channel.joint].pouch_interior
        length = channel.centreline.difference(channel.port).difference(interior).length * M_PER_MM
        across = laminate.linkage.joint(channel.joint).spec.pouch.length_mm * M_PER_MM
        pouch = pouch_volume_m3(across, interior.area * M_PER_MM**2 / across, POUCH_HALF_ANGLE_RAD)
        duct = width * height * length
        out[(channel.joint, channel.face)] = PouchChannel(
            channel.joint, channel.face, length, width, height, pouch, duct,
            duct_resistance_ns_per_m5(length, width, height), gas_compliance_m5_per_n(pouch + duct))
    return out


def _pouch_layer(laminate: Laminate, face: str) -> Layer:
    """The pouch layer of ``face`` nearest the rigid layer (the one a channel's inner ply is bonded to)."""
    design = laminate.design
    layers = [layer for layer in design.layers if layer.role == "pouch" and face_of_layer(design, layer.name) == face]
    return layers[-1] if face == "top" else layers[0]
