"""The two numerical steps of the forward pouch model, without scipy.optimize.

The forward model needs the zero of a falling function on a known bracket (the pouch half-angle
for a chord, the bend at which the chord reaches a length) and the peak of a torque curve. Both
functions are smooth with analytic derivatives the model already has (``d sinc``, and the moment
arm ``r = -dc/dphi``), so Newton's method, kept inside the bracket, reaches the double-precision
root in a handful of steps. scipy.optimize would do the same but costs ~0.2 s of imports per
process, half of ``laminate check``'s start-up budget; the inverse design (``design-joint``),
which really optimises, still uses it. ``tests/test_joint_physics.py`` checks both against
scipy.optimize.
"""

from __future__ import annotations

import math
from collections.abc import Callable

MAX_STEPS = 200
"""Newton-or-bisection steps before giving up (bisection alone halves a bracket of pi to one
double's resolution in ~60)."""
SCAN_POINTS = 64
"""Intervals of :func:`peak_on`'s first scan (which finds the peak among any others)."""
REFINE_POINTS = 8
"""Intervals of each refining scan: the bracket shrinks fourfold a round."""
PEAK_TOLERANCE = 1e-12
"""The refining stops when the bracket is this fraction of the first one: the clamped torque
curve peaks at a kink, where the value's error is about the bracket times the slope."""


def falling_root(f: Callable[[float], float], slope: Callable[[float], float], lo: float, hi: float,
                 start: float | None = None) -> float:
    """The ``x`` in ``[lo, hi]`` where ``f`` (decreasing, ``f(lo) >= 0 >= f(hi)``) is zero.

    Newton steps on the derivative ``slope``; a step that would leave the bracket (or a slope that
    is not negative) bisects instead, and the bracket shrinks round every evaluation, so the
    search always converges. Stops when a step no longer moves ``x`` by more than a few ulps.
    """
    x = min(max(start if start is not None else 0.5 * (lo + hi), lo), hi)
    for _ in range(MAX_STEPS):
        value = f(x)
        if value == 0.0:
            return x
        if value > 0.0:
            lo = x
        else:
            hi = x
        d = slope(x)
        step = x - value / d if d < 0.0 else math.nan
        nxt = step if lo < step < hi else 0.5 * (lo + hi)
        if abs(nxt - x) <= 4.0 * math.ulp(max(abs(x), abs(nxt))) or nxt in (lo, hi):
            return nxt
        x = nxt
    return x


def peak_on(f: Callable[[float], float], lo: float, hi: float) -> tuple[float, float]:
    """(max f, where) of ``f`` on ``[lo, hi]``: a scan of :data:`SCAN_POINTS` intervals, then
    scans of :data:`REFINE_POINTS` over the two intervals round the best point so far, until the
    bracket is :data:`PEAK_TOLERANCE` of the first. Finds the highest peak the first scan sees;
    ``f`` need only be continuous (the clamped torque curve has a kink at its peak)."""
    best_x, best = lo, f(lo)
    points, smallest = SCAN_POINTS, (hi - lo) * PEAK_TOLERANCE
    while hi - lo > smallest:
        xs = [lo + (hi - lo) * i / points for i in range(points + 1)]
        values = [f(x) for x in xs]
        i = max(range(len(xs)), key=lambda k: values[k])
        if values[i] > best:
            best_x, best = xs[i], values[i]
        lo, hi = xs[max(i - 1, 0)], xs[min(i + 1, points)]
        points = REFINE_POINTS
    return best, best_x
