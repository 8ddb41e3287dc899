"""Bench logs made ready for the fits: each log a segment on a uniform time grid (the sampling
interval), the joint angles (the reference channel where there is one, else the deterministic
estimate (15) from the sensor lines the design gives), and low-passed copies with their rates
and accelerations for the quasi-static fits."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d
from scipy.signal import butter, sosfiltfilt

from kinematics.bench.log import Log
from kinematics.control.estimation import EstimatorParams, deterministic_estimate

# The quasi-static fits see the motion below this frequency: the sweeps (1/12 Hz) pass, the link's
# ringing (several Hz on the Table 2 joint) and the sensor noise do not.
STATIC_CUTOFF_HZ = 1.0
# A segment's first part, while the filters start up, is left out of the static fit.
FILTER_EDGE_S = 1.0
# Quasi-static rows: every pressure changing slowly and holding no fast content (within this of
# its low-passed copy over the window around): sweeps and settled plateaus, not steps or chirps,
# where the model of filtered signals is not the filtered model.
QUASI_STATIC_RATE_PSI_S = 1.0
QUASI_STATIC_DEVIATION_PSI = 0.08
QUASI_STATIC_WINDOW_S = 0.5


@dataclass(frozen=True)
class Segment:
    """One log on a uniform grid: rows T, joints n."""

    dt_s: float
    t_s: np.ndarray
    angle_rad: np.ndarray
    """(T, n) reference angle, else deterministic estimate"""
    from_reference: tuple[bool, ...]
    sensor_v: np.ndarray
    """(T, n, 2)"""
    pressure_psi: np.ndarray
    """(T, n, 2)"""
    volts: np.ndarray
    """(T, n, 2) commanded after each row"""
    smooth: np.ndarray
    """(3, T, n): low-passed angle, its rate and its acceleration"""
    smooth_pressure: np.ndarray
    """(T, n, 2) low-passed pressure"""

    @property
    def inner(self) -> np.ndarray:
        """Rows away from the segment's ends (the zero-phase filter's edges)."""
        return (self.t_s >= self.t_s[0] + FILTER_EDGE_S) & (self.t_s <= self.t_s[-1] - FILTER_EDGE_S)

    def quasi_static(self, joints: list[int]) -> np.ndarray:
        """Inner rows where every pressure of ``joints`` changes slowly and smoothly."""
        p, smooth = self.pressure_psi[:, joints], self.smooth_pressure[:, joints]
        deviation = np.abs(p - smooth).reshape(p.shape[0], -1).max(axis=1)
        deviation = maximum_filter1d(deviation, size=max(1, int(QUASI_STATIC_WINDOW_S / self.dt_s)))
        rate = np.abs(np.gradient(smooth, self.dt_s, axis=0)).reshape(p.shape[0], -1).max(axis=1)
        return self.inner & (deviation < QUASI_STATIC_DEVIATION_PSI) & (rate < QUASI_STATIC_RATE_PSI_S)


def _uniform(t: np.ndarray, values: np.ndarray, grid: np.ndarray, hold: bool = False) -> np.ndarray:
    flat = values.reshape(values.shape[0], -1)
    if hold:  # a command holds from its row to the next
        index = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, t.size - 1)
        out = flat[index]
    else:
        out = np.column_stack([np.interp(grid, t, flat[:, c]) for c in range(flat.shape[1])])
    return out.reshape((grid.size,) + values.shape[1:])


def lowpass(x: np.ndarray, dt_s: float, cutoff_hz: float = STATIC_CUTOFF_HZ) -> np.ndarray:
    """Zero-phase 4th-order Butterworth along axis 0."""
    sos = butter(4, cutoff_hz, fs=1.0 / dt_s, output="sos")
    return sosfiltfilt(sos, x, axis=0)


def segment_of(log: Log, dt_s: float, estimators: tuple[EstimatorParams, ...]) -> Segment:
    """``log`` resampled every ``dt_s``; the angles as described in the module docstring."""
    t = log.t_s
    keep = np.isfinite(t)
    grid = np.arange(t[keep][0], t[keep][-1], dt_s)
    ref = log.has_reference
    n = len(log.names)
    angle = np.empty((log.t_s.size, n))
    for i in range(n):
        if ref[i]:
            angle[:, i] = log.reference_rad[:, i]
        else:
            e = estimators[i]
            angle[:, i] = [deterministic_estimate(e, float(v0), float(v1)) for v0, v1 in log.sensor_v[:, i]]
    a = _uniform(t, angle, grid)
    smooth = lowpass(a, dt_s)
    rate = np.gradient(smooth, dt_s, axis=0)
    acc = np.gradient(rate, dt_s, axis=0)
    p = _uniform(t, log.pressure_psi, grid)
    return Segment(dt_s, grid, a, ref, _uniform(t, log.sensor_v, grid), p, _uniform(t, log.volts, grid, hold=True),
                   np.stack([smooth, rate, acc]), lowpass(p, dt_s))


def steps_of(seg: Segment, joint: int, min_jump_v: float, hold_s: float) -> list[tuple[int, int]]:
    """(first, last) rows of every window after a step of one of the joint's pump commands by at
    least ``min_jump_v``, lasting until the next such step or ``hold_s``."""
    v = seg.volts[:, joint]
    jumps = np.nonzero(np.any(np.abs(np.diff(v, axis=0)) >= min_jump_v, axis=1))[0] + 1
    out = []
    hold = round(hold_s / seg.dt_s)
    for k, start in enumerate(jumps):
        end = min(jumps[k + 1] if k + 1 < jumps.size else seg.t_s.size, start + hold, seg.t_s.size)
        if end - start >= max(10, math.ceil(0.5 / seg.dt_s)):
            out.append((int(start), int(end)))
    return out
