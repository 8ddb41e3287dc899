"""Angle limits of one side of a joint: the pouch's stroke, the links colliding across the gap,
and folding flat (docs/model.md §6). Radians; ``inf`` for a limit that is never reached."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from laminate.joint_physics.hinge import PouchGeometry, joint_chord_m, moment_arm_m
from laminate.joint_physics.roots import falling_root

FOLD_FLAT_RAD = math.pi
"""The fold-flat ceiling: the links lie face to face (the thesis's "theoretical 180 degrees")."""

LimitName = Literal["stroke", "collision", "fold_flat"]


@dataclass(frozen=True)
class AngleLimits:
    """The three angle limits of one side and the one that binds, rad (``inf``: never reached)."""

    stroke_rad: float
    """where the pouch is fully round: chord ``2 l / pi``"""
    collision_rad: float
    """where the links meet across the gap at the pouch plane"""
    fold_flat_rad: float
    """the ceiling, pi"""

    @property
    def limit_rad(self) -> float:
        return min(self.stroke_rad, self.collision_rad, self.fold_flat_rad)

    @property
    def binding(self) -> LimitName:
        """The limit that binds (ties go to the first of stroke, collision, fold_flat)."""
        values: dict[LimitName, float] = {
            "stroke": self.stroke_rad, "collision": self.collision_rad, "fold_flat": self.fold_flat_rad,
        }
        return min(values, key=lambda k: values[k])


def stroke_limit_rad(pouch: PouchGeometry) -> float:
    """Bend at which the chord reaches ``2 l / pi`` (the pouch is round), rad; ``inf`` if beyond pi."""
    target = 2.0 * pouch.length_m / math.pi
    if joint_chord_m(pouch, math.pi) >= target:
        return math.inf
    # the chord falls monotonically on [0, pi]: its slope is minus the moment arm, r > 0 for both models
    return falling_root(lambda p: joint_chord_m(pouch, p) - target, lambda p: -moment_arm_m(pouch, p), 0.0, math.pi)


def collision_limit_rad(pouch: PouchGeometry) -> float:
    """Bend at which the gap closes at the pouch plane, rad: pin ``2 atan(g / 2h)``, arc ``g / h``."""
    g, h = pouch.gap_m, pouch.offset_m
    if pouch.model == "pin_hinge":
        return 2.0 * math.atan2(g, 2.0 * h)
    return g / h if h > 0 else math.inf


def angle_limits(pouch: PouchGeometry) -> AngleLimits:
    """Stroke, collision and fold-flat limits of one side."""
    return AngleLimits(stroke_limit_rad(pouch), collision_limit_rad(pouch), FOLD_FLAT_RAD)
