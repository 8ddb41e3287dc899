"""Niiyama's pouch (Soft Robotics 2015), docs/model.md §6: chord, volume and tension of an
inextensible film pouch of flat length ``l`` and width ``D`` at inflation half-angle ``t`` (0
flat, pi/2 round). SI units."""

from __future__ import annotations

import math

from laminate.joint_physics.roots import falling_root

MAX_CONTRACTION = 1.0 - 2.0 / math.pi
"""Largest contraction of an ideal pouch (fully round, ``t = pi/2``): 36.3 % (Niiyama 2015)."""


def sinc(x: float) -> float:
    """sin(x)/x, exact at 0."""
    return 1.0 - x * x / 6.0 if abs(x) < 1e-4 else math.sin(x) / x


def dsinc(x: float) -> float:
    """d/dx of sin(x)/x."""
    return -x / 3.0 if abs(x) < 1e-4 else (x * math.cos(x) - math.sin(x)) / (x * x)


def pouch_chord_m(length_m: float, half_angle_rad: float) -> float:
    """Chord of an inflated pouch, ``L(t) = l sin(t)/t``, m."""
    return length_m * sinc(half_angle_rad)


def pouch_volume_m3(length_m: float, width_m: float, half_angle_rad: float) -> float:
    """Inflated volume ``V(t) = D l^2 (t - sin t cos t) / (2 t^2)``, m^3."""
    t = half_angle_rad
    if t < 1e-4:  # t - sin t cos t = 2t^3/3 - 2t^5/15 + ...
        return width_m * length_m**2 * (t / 3.0 - t**3 / 15.0)
    return width_m * length_m**2 * (t - math.sin(t) * math.cos(t)) / (2.0 * t * t)


def pouch_tension_n(pressure_pa: float, length_m: float, width_m: float, half_angle_rad: float) -> float:
    """Ideal pouch tension by virtual work, ``F = P D l cos(t)/t``, N (infinite at ``t = 0``)."""
    t = half_angle_rad
    if t <= 0.0:
        return math.inf
    return pressure_pa * width_m * length_m * math.cos(t) / t


def half_angle_for_ratio(chord_ratio: float) -> float:
    """The half-angle ``t`` in [0, pi/2] at which ``sin(t)/t`` equals ``chord_ratio``, rad.

    Ratios at or above 1 give 0 (flat); at or below ``2/pi`` give pi/2 (round: the pouch can
    contract no further and goes slack).
    """
    if chord_ratio >= 1.0:
        return 0.0
    if chord_ratio <= 2.0 / math.pi:
        return math.pi / 2.0
    # start at the root of the series 1 - t^2/6 + t^4/120 = ratio (a quadratic in t^2): a few
    # Newton steps from there reach the root to the last digit
    u = 60.0 * (1.0 / 6.0 - math.sqrt(max(1.0 / 36.0 - (1.0 - chord_ratio) / 30.0, 0.0)))
    return falling_root(lambda t: sinc(t) - chord_ratio, dsinc, 0.0, math.pi / 2.0, math.sqrt(u))
