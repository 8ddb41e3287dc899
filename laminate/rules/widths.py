"""Widths by opening: the narrowest neck or strip of a polygon, measured the way a laser part
fails (an erosion then dilation by half the width, mitre joins, that loses area)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from laminate.layout.base.shapes import polygons

# Widths are resolved by bisection up to this many times the limit; wider features report the cap.
WIDTH_CAP_FACTOR = 10.0
WIDTH_ITERATIONS = 15
# Area an opening may lose before a feature counts as narrower than the opening, mm^2 (a 10 um
# square; buffer round-off on parts of a few thousand mm^2 is orders of magnitude smaller).
LOST_AREA_TOL_MM2 = 1e-4
# ... and per millimetre of its boundary, mm^2/mm: a 10 nm strip along it (an opening next to a
# faceted round corner comes back that far off along the whole edge beside it).
LOST_AREA_PER_MM = 1e-5
# Vertices within this of the line through their neighbours are dropped before a width is
# measured, mm (the outline's vertices sit on a 1e-9 mm grid; nothing real is this small).
WIDTH_SIMPLIFY_MM = 1e-7
# The width, as a fraction of the cap, at which each shape's erosion is tried once before the
# bisection: the bisection's fourth width when the three above it fail (cap / 2**3, so the
# same width). An erosion many times wider than its shape is GEOS's slow case (the offset curve
# loops back across the whole shape: ~10x an erosion near the shape's width) and can only come
# out empty; a shape already emptied here is emptied by every wider erosion, so those widths
# are answered without GEOS (the answer it gives: the opening is empty).
EMPTY_PROBE_FRACTION = 1.0 / 8.0

_MITRE: dict[str, Any] = {"join_style": "mitre", "mitre_limit": 10.0}


def narrowest_widths(shapes: Sequence[BaseGeometry], cap: float) -> np.ndarray:
    """For each polygon, the widest w (<= cap) whose opening (erode then dilate by w/2, mitre
    joins) loses no area: the width of its narrowest neck or strip, mm."""
    if not shapes:
        return np.zeros(0)
    # vertices off the line of their neighbours by round-off (a cut's corner rebuilt from two
    # differences) leave micro-zigzags whose mitres the opening clips: drop them first
    geoms = shapely.simplify(np.asarray(shapes, dtype=object), WIDTH_SIMPLIFY_MM)
    # the area an opening may lose and the shape still count as whole: round-off along every
    # edge (a long edge next to a sharp corner comes back a hair off), or a 10 um square
    allowed = np.maximum(LOST_AREA_TOL_MM2, LOST_AREA_PER_MM * shapely.length(geoms))
    areas = shapely.area(geoms) - allowed
    with np.errstate(divide="ignore", invalid="ignore"):  # GEOS on parts an erosion empties
        probe = EMPTY_PROBE_FRACTION * cap
        emptied = shapely.is_empty(shapely.buffer(geoms, -probe / 2.0, **_MITRE))

        def whole(which: np.ndarray, width: np.ndarray) -> np.ndarray:
            # an opening is inside its shape, so the area it loses is the area difference
            ok = areas[which] <= 0.0  # the answer where the erosion is empty
            run = ~(emptied[which] & (width >= probe))
            g, w = geoms[which][run], width[run]
            opened = shapely.buffer(shapely.buffer(g, -w / 2.0, **_MITRE), w / 2.0, **_MITRE)
            ok[run] = areas[which][run] - shapely.area(opened) <= 0.0
            return ok

        return _bisect(len(geoms), cap, whole)


def width_resolution(cap: float) -> float:
    """How far a width :func:`narrowest_widths` reports may lie from the true one, mm: half the
    last bracket (a shape exactly as wide as a limit reads up to this much either side of it)."""
    return cap / 2.0 ** (WIDTH_ITERATIONS + 1)


def _bisect(n: int, cap: float, whole: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    out = np.full(n, cap)
    todo = np.nonzero(~whole(np.arange(n), out))[0]
    lo, hi = np.zeros(len(todo)), np.full(len(todo), cap)
    for _ in range(WIDTH_ITERATIONS):
        mid = (lo + hi) / 2.0
        ok = whole(todo, mid)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    out[todo] = (lo + hi) / 2.0  # the width lies in [lo, hi): report the middle
    return out


def thin_spot(shape: BaseGeometry, width: float) -> tuple[float, float]:
    """A point where ``shape`` is narrower than ``width`` (falls back to a point of it)."""
    opened = shape.buffer(-width / 2.0, **_MITRE).buffer(width / 2.0, **_MITRE)
    lost = shape.difference(opened)
    pieces = polygons(lost)
    spot = (pieces[0] if pieces else shape).representative_point()
    return (spot.x, spot.y)
