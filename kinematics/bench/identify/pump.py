"""The pump map (7) and each pump-channel's dynamics (18)-(21).

- **A_p**: ``P_ss = A_p V`` by least squares over every plateau (both commands held for at least
  :data:`PLATEAU_S`; the last :data:`SETTLED_S` of each), no intercept, as the thesis fitted it.
- **Dynamics**: (21) from voltage to pouch pressure is
  ``G(s) = g (w_n^2 / z) (s + z) / ((s^2 + 2 zeta w_n s + w_n^2)(tau_c s + 1))``: the pump's
  second-order mode (w_n, zeta), the zero ``z = b_m / J_m`` of the motor's speed, the channel's
  ``tau_c = R_f C_f`` and the DC gain g. Fitted per channel by simulating G (its exact ZOH
  discretisation) from the commanded voltages, as PWM quantises them and one sample late (the
  link's latency), against the measured pressure over the whole log.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import cont2discrete, lfilter

from kinematics.bench.identify.data import Segment
from kinematics.bench.identify.stats import Estimate, rms, standard_errors
from laminate.design.hardware import PWM_FULL_SCALE

PLATEAU_S = 1.5
SETTLED_S = 0.5
# bounds of the dynamic fit, s: below the lower one the channel pole is beyond any sampling rate
CHANNEL_TIME_CONSTANT_BOUNDS_S = (1e-4, 1.0)


@dataclass(frozen=True)
class PumpMapFit:
    a_p: np.ndarray
    """2 x 2, psi/V"""
    stderr: np.ndarray
    residual_psi: float
    plateaus: int


@dataclass(frozen=True)
class ChannelFit:
    dc_gain_psi_per_v: Estimate
    natural_frequency_rad_s: Estimate
    damping_ratio: Estimate
    zero_rad_s: Estimate
    """b_m / J_m"""
    channel_time_constant_s: Estimate
    residual_psi: float
    data: tuple[np.ndarray, np.ndarray, np.ndarray]
    """(t, measured, simulated) pressure of the first segment, psi"""

    def values(self) -> dict[str, Estimate]:
        return {"dc_gain_psi_per_v": self.dc_gain_psi_per_v, "natural_frequency_rad_s": self.natural_frequency_rad_s,
                "damping_ratio": self.damping_ratio, "zero_rad_s": self.zero_rad_s,
                "channel_time_constant_s": self.channel_time_constant_s}


def plateaus(seg: Segment, joint: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(volts (2,), mean pressure (2,)) of every settled plateau of the joint's commands."""
    v = seg.volts[:, joint]
    change = np.nonzero(np.any(np.diff(v, axis=0) != 0.0, axis=1))[0] + 1
    bounds = np.concatenate([[0], change, [v.shape[0]]])
    need, settled = int(PLATEAU_S / seg.dt_s), int(SETTLED_S / seg.dt_s)
    return [(v[a], seg.pressure_psi[b - settled:b, joint].mean(axis=0)) for a, b in itertools.pairwise(bounds) if b - a >= need]


def fit_pump_map(segments: list[Segment], joint: int) -> PumpMapFit | None:
    pts = [p for seg in segments for p in plateaus(seg, joint)]
    if len(pts) < 3:
        return None
    volts = np.array([v for v, _ in pts])
    pressure = np.array([p for _, p in pts])
    a_p = np.empty((2, 2))
    err = np.empty((2, 2))
    resid = []
    for row in range(2):
        coef, *_ = np.linalg.lstsq(volts, pressure[:, row], rcond=None)
        r = pressure[:, row] - volts @ coef
        a_p[row], err[row] = coef, standard_errors(volts, r)
        resid.append(r)
    return PumpMapFit(a_p, err, rms(np.concatenate(resid)), len(pts))


def transfer(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of G at x = log (g, w_n, zeta, z, tau_c)."""
    g, wn, zeta, z, tau = np.exp(x)
    num = g * wn * wn / z * np.array([1.0, z])
    den = np.polymul([1.0, 2.0 * zeta * wn, wn * wn], [tau, 1.0])
    return num, den


def simulate(x: np.ndarray, volts: np.ndarray, dt: float) -> np.ndarray:
    num, den = transfer(x)
    b, a, _ = cont2discrete((num, den), dt, method="zoh")
    return lfilter(np.ravel(b), a, volts)


def fit_channel(segments: list[Segment], joint: int, side: int, supply_v: float, start: np.ndarray) -> ChannelFit:
    """``start``: log (g, w_n, zeta, z, tau_c) to start from (the design's pump)."""
    series = []
    for seg in segments:
        pwm = np.round(seg.volts[:, joint, side] / supply_v * PWM_FULL_SCALE) / PWM_FULL_SCALE * supply_v
        applied = np.concatenate([[0.0], pwm[:-1]])  # one sample late
        series.append((seg.t_s, applied, seg.pressure_psi[:, joint, side], seg.dt_s))

    def residuals(x: np.ndarray) -> np.ndarray:
        return np.concatenate([simulate(x, u, dt) - p for _, u, p, dt in series])

    lo, hi = (math.log(b) for b in CHANNEL_TIME_CONSTANT_BOUNDS_S)
    lower = np.array([math.log(1e-3), math.log(0.05), math.log(0.02), math.log(1e-3), lo])
    upper = np.array([math.log(10.0), math.log(500.0), math.log(20.0), math.log(1e3), hi])
    result = least_squares(residuals, np.clip(start, lower + 1e-6, upper - 1e-6), bounds=(lower, upper))
    err = standard_errors(np.asarray(result.jac), result.fun)  # dense: least_squares' default
    values = np.exp(result.x)
    gain, wn, zeta, zero, tau = (Estimate(float(v), float(v * e)) for v, e in zip(values, err, strict=True))
    t, u, p, dt = series[0]
    return ChannelFit(gain, wn, zeta, zero, tau, rms(result.fun), (t, p, simulate(result.x, u, dt)))
