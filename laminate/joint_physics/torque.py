"""The torque a pouch gives its joint, by virtual work (docs/model.md §6): the torque curve with
the flat clamp, the blocked and peak torques, and the work-equivalent lumped stiffness. SI units."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

from laminate.joint_physics.hinge import PouchGeometry, half_angle_at, moment_arm_m, volume_at_m3
from laminate.joint_physics.limits import angle_limits
from laminate.joint_physics.pouch import half_angle_for_ratio, pouch_tension_n
from laminate.joint_physics.roots import peak_on

FLAT_CLAMP_CONTRACTION = 0.01
"""The ideal tension ``P D l cos(t)/t`` is infinite at the flat pouch (``t -> 0``). Film stretch,
the finite seals and the slack a laminated pouch always has mean a real pouch never pulls as if
flatter than a small contraction, so the tension is clamped (as docs/model.md §6 asks) at its value at
1 % contraction: ``t >= 0.245 rad``, ``F <= 3.95 P D l``. At the flat joint the moment arm is
only ``h``, so the clamped torque rises over the first degrees as the chord tilts (the arm grows
by ``l/2 sin(phi/2)``) before it falls to zero at the stroke limit. Blocked torques depend on this
choice; angle limits and the lumped stiffness (work-equivalent, see
:func:`stiffness_coefficient_m3`) do not."""


@functools.cache
def flat_clamp_half_angle_rad() -> float:
    """The smallest half-angle the tension is evaluated at (see :data:`FLAT_CLAMP_CONTRACTION`),
    rad (a root find, made once)."""
    return half_angle_for_ratio(1.0 - FLAT_CLAMP_CONTRACTION)


def pouch_torque_nm(pouch: PouchGeometry, pressure_pa: float, phi_rad: float, clamp: bool = True) -> float:
    """Static torque of one pouch at gauge pressure ``P`` and bend ``phi`` toward its face, N m.

    By virtual work ``tau = P dV/dphi = F(P, t) r(phi)``; zero once the pouch is round (past the
    stroke limit it goes slack). With ``clamp`` the tension is evaluated no flatter than
    :func:`flat_clamp_half_angle_rad`, where the ideal model is singular; ``clamp=False`` gives
    the ideal (infinite at ``phi = 0`` when ``h > 0``).

    ``phi`` must be in [0, pi]: on the other side of flat this pouch is the tension film the hinge
    turns about and does no work in this model.
    """
    if not 0.0 <= phi_rad <= math.pi + 1e-12:
        raise ValueError(f"bend angle {phi_rad} rad is outside [0, pi] (a pouch works on its own side)")
    t = half_angle_at(pouch, phi_rad)
    if t >= math.pi / 2.0:
        return 0.0
    if clamp:
        t = max(t, flat_clamp_half_angle_rad())
    return pouch_tension_n(pressure_pa, pouch.length_m, pouch.width_m, t) * moment_arm_m(pouch, phi_rad)


def torque_per_pascal_m3(pouch: PouchGeometry, phi_rad: float) -> float:
    """``tau / P`` (clamped), m^3 = N m/Pa: the torque is linear in pressure."""
    return pouch_torque_nm(pouch, 1.0, phi_rad)


def stiffness_coefficient_m3(pouch: PouchGeometry, rest_rad: float | None = None) -> float:
    """Geometric pressure-to-stiffness ``c`` of docs/model.md §2, ``k = c P``, in N m/(rad Pa) = m^3.

    The lumped model makes the pouch a linear spring ``c P (theta_rest - phi)``. The ideal torque
    is singular at the flat pouch, so there is no tangent to take at ``phi = 0``; instead ``c`` is
    the *work-equivalent* linearisation: the linear spring that does the same work over
    ``[0, theta_rest]`` as the pouch, ``c theta_rest^2 / 2 = V(theta_rest)`` (since
    ``tau = P dV/dphi``). It is exact in energy and independent of the flat clamp.
    ``rest_rad`` defaults to the side's binding angle limit.
    """
    rest = angle_limits(pouch).limit_rad if rest_rad is None else rest_rad
    return 2.0 * volume_at_m3(pouch, rest) / (rest * rest)


def blocked_torque_nm(pouch: PouchGeometry, pressure_pa: float) -> float:
    """Torque at the flat joint (``phi = 0``) with the flat clamp, N m: ``F_clamp h``."""
    return pouch_torque_nm(pouch, pressure_pa, 0.0)


def peak_torque_nm(pouch: PouchGeometry, pressure_pa: float, upto_rad: float | None = None) -> tuple[float, float]:
    """(torque N m, bend rad): the peak of the clamped torque curve on ``[0, upto]`` (default:
    the side's angle limit), by a scan refined round its best point (:func:`roots.peak_on`)."""
    upto = angle_limits(pouch).limit_rad if upto_rad is None else upto_rad
    return peak_on(lambda p: pouch_torque_nm(pouch, pressure_pa, p), 0.0, upto)


def joint_torque_curve(pouch: PouchGeometry, pressure_pa: float, phis_rad: Sequence[float]) -> list[float]:
    """``pouch_torque_nm`` at each bend angle (own frame), N m."""
    unit = [torque_per_pascal_m3(pouch, p) for p in phis_rad]
    return [pressure_pa * u for u in unit]

