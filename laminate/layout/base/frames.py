"""Points of the fabrication plane (:data:`Vec`, mm), local frames (``s`` along a joint's axis,
``t`` across it) and what they measure: the stretches of ``s`` over which a whole segment across
lies in a shape."""

from __future__ import annotations

from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

Vec = tuple[float, float]
"""a point (or a direction) of the fabrication plane, mm"""

# Closing applied to a union of pieces that share edges, so round-off cracks vanish, mm.
CRACK_MM = 1e-7


class LocalFrame(Protocol):
    """A plane frame (``s``, ``t``) that draws rectangles in it and takes points into it."""

    def rect(self, s0: float, s1: float, t0: float, t1: float) -> Polygon: ...

    def locals(self, coords: np.ndarray) -> np.ndarray: ...


def full_height_intervals(frame: LocalFrame, shape: BaseGeometry, s0: float, s1: float, t0: float,
                          t1: float) -> list[tuple[float, float]]:
    """The intervals of ``s`` in [s0, s1] at which the whole segment from ``t0`` to ``t1`` lies in
    ``shape``: the complement of the shadow along ``t`` of what the box lacks, mm. Exact but for
    :data:`CRACK_MM` at the box's ends in ``t`` (where its edges would lie on the shape's own)."""
    box = frame.rect(s0, s1, t0 + CRACK_MM, t1 - CRACK_MM)
    # the shape grown by a crack's width, so a round-off spike of the difference along an edge
    # the two share cannot throw a shadow across the whole box
    missing = box.difference(shape.buffer(CRACK_MM, join_style="mitre"))
    blocked = []
    for part in getattr(missing, "geoms", [missing]):
        if isinstance(part, Polygon) and part.area > 1e-12:
            s = frame.locals(shapely.get_coordinates(part))[:, 0]
            blocked.append((float(s.min()), float(s.max())))
    free, at = [], s0
    for lo, hi in sorted(blocked):
        if lo > at:
            free.append((at, lo))
        at = max(at, hi)
    if at < s1:
        free.append((at, s1))
    return free
