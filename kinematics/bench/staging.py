"""The staged identification experiment: a slow, small probe first, then the program scaled to what
it measured, so that no part of it drives a joint past the design's limits on a robot the tool
does not know (``laminate experiment --kind probe``, then ``--kind identify --probe LOG.csv``).

The probe is the identification program (:mod:`kinematics.bench.experiment`) at small
amplitudes: its sweep at a voltage ratio of :data:`PROBE_SCALES`' 1.5, its steps at a fifth of
their size, its chirp at a fifth of its amplitude, on the same time scale (the chirp must dwell on
each frequency as long as the full one will). From its log, per joint (the reference channel's
angle where there is one, else the deterministic estimate (15) from the design's sensor lines):

- the angle in the middle, ``theta_mid`` (the median over the probe);
- the sweep's static gain on each side: the low-passed angle against the pumps' antagonistic
  fraction ``(V0 - V1) / (V0 + V1)``, which (5) makes linear for alike pouches and pumps
  (``theta = mid + half (V0 - V1) / (V0 + V1)``): a line through the middle fitted to each side;
- the steps' and the chirp's largest excursion from the middle, which carry the link's and the
  pumps' dynamics (a lightly damped link swings past its equilibrium; a chirp can ring it up).

The program then takes, per joint, the largest sweep ratio, step size and chirp amplitude whose
predicted excursion stays :data:`SAFETY` of the way to :data:`HEADROOM_DEG` inside the design's
limits (the safety stop is ``limit_margin_deg`` beyond them), excursions scaled linearly from the
probe (conservative: (5) saturates towards the limits), never more than the nominal program's
steps and chirp, nor a sweep past :data:`MAX_SWEEP_FRACTION` of the way to the limits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from kinematics.bench.experiment import DURATION_S, Scales, joint_volts, part_of
from kinematics.bench.identify.data import segment_of
from kinematics.bench.log import Log
from kinematics.bench.model import BenchModel
from kinematics.plant.pouch import JointParams
from kinematics.plant.pump import V_MAX_V

PROBE_SCALES = Scales(sweep_ratio=1.5, step_scale=0.2, chirp_amplitude=0.04, sweep_ratio_bottom=1.5)
HEADROOM_DEG = 5.0
"""How far inside the design's limits the program aims its largest excursion, deg."""
SAFETY = 0.55
"""The share of the room to :data:`HEADROOM_DEG` a predicted excursion of the steps or chirp may take:
on the emulated 3-DOF under gravity every joint's steps at once took a joint up to 1.4x further
than its probe's steps predict (the other joints' steps move its load)."""
SWEEP_SAFETY = 0.6
"""The same for the sweeps: on the emulated plants (every value 40 % off, limits 15 deg off) the
full sweep went up to 1.45x further than the probe's steady pump maps predict (a pump's pressure
lags its voltage, so the emptier pouch drains further while the other fills)."""
MAX_SWEEP_RATIO = 39.0
"""The sweep's voltage ratio at most: (V0 - V1) / (V0 + V1) = 0.95, 95 % of the way to a limit by
(5) with linear pumps, so the emptier pouch still holds some pressure."""
MIN_SWEEP_RATIO = 1.2
MIN_FRACTION = 1e-3
PROBE_GRID_S = 0.01  # the program's rows
MIN_EXCURSION_RAD = math.radians(0.2)
"""An excursion the probe measured below this (noise) is taken as this."""


@dataclass(frozen=True)
class ProbeMeasurement:
    """What the probe measured of one joint (rad; gains in rad per unit antagonistic pressure fraction)."""

    theta_mid_rad: float
    gain_top_rad: float
    """angle gained per unit of (P0 - P1) / (P0 + P1) above the middle, in the sweeps"""
    gain_bottom_rad: float
    """angle lost per unit of the fraction below the middle (positive)"""
    steps_gain_rad: float
    """the steps' largest excursion from the middle over the largest fraction they reach"""
    chirp_gain_rad: float
    pump_map: tuple[tuple[float, float], tuple[float, float]]
    """each pump's steady pressure against its voltage, (psi per V, psi at 0 V): (7) with its dead band"""

    def fraction(self, volts: np.ndarray) -> np.ndarray:
        """The antagonistic pressure fraction the pumps hold at ``volts`` ((rows, 2), V)."""
        p = np.stack([np.maximum(a * volts[:, k] + b, 0.0) for k, (a, b) in enumerate(self.pump_map)], axis=1)
        return (p[:, 0] - p[:, 1]) / np.maximum(p[:, 0] + p[:, 1], 1e-9)


def measure_probe(model: BenchModel, log: Log, duration_s: float = DURATION_S,
                  probe_scales: Scales = PROBE_SCALES) -> tuple[ProbeMeasurement, ...]:
    """Each joint's :class:`ProbeMeasurement` from the log of the probe program of ``duration_s``.
    Raises ValueError if the log does not hold the probe's sweeps."""
    dt = model.hardware.sampling_interval_ms * 1e-3
    seg = segment_of(log, dt, model.estimators)
    part = part_of((seg.t_s - seg.t_s[0]) * DURATION_S / duration_s)
    sweep = seg.inner & (part == 0)
    if np.count_nonzero(sweep) < 10:
        raise ValueError("the probe's log does not hold its sweeps (it stopped in its first seconds)")
    vmax = min(model.hardware.supply_v, V_MAX_V)
    out = []
    for i in range(len(model.names)):
        theta, smooth, p = seg.angle_rad[:, i], seg.smooth[0][:, i], seg.smooth_pressure[:, i]
        mid = float(np.median(theta))
        pump_map = tuple(tuple(float(c) for c in np.polyfit(seg.volts[sweep, i, k], p[sweep, k], 1)) for k in (0, 1))
        fraction = (p[:, 0] - p[:, 1]) / np.maximum(p[:, 0] + p[:, 1], 1e-9)
        gains = []
        for side in (1.0, -1.0):
            rows = sweep & (side * fraction > 0.02)
            x, y = fraction[rows], smooth[rows] - mid
            gains.append(abs(float(x @ y / (x @ x))) if x.size > 5 else math.nan)
        m = ProbeMeasurement(mid, gains[0], gains[1], 0.0, 0.0, pump_map)  # type: ignore[arg-type]
        excursion = [max(float(np.max(np.abs(theta[part == k] - mid), initial=0.0)), MIN_EXCURSION_RAD)
                     / max(_max_fraction(m, k, probe_scales, vmax), MIN_FRACTION) for k in (1, 2)]
        out.append(replace(m, steps_gain_rad=excursion[0], chirp_gain_rad=excursion[1]))
    return tuple(out)


def _max_fraction(m: ProbeMeasurement, part: int, scales: Scales, vmax: float, side: float = 0.0) -> float:
    """The largest pressure fraction part ``part`` (0 sweeps, 1 steps, 2 chirps) of the program
    holds at ``scales`` by the probe's pump maps: its magnitude, or (``side`` +-1) that side's."""
    u = np.arange(0.0, DURATION_S, PROBE_GRID_S)
    u = u[part_of(u) == part]
    f = m.fraction(joint_volts(u, vmax, scales))
    return float(np.max(np.abs(f)) if side == 0.0 else np.max(side * f, initial=0.0))


def _largest(limit: float, excursion: Callable[[float], float], low: float, high: float) -> float:
    """The largest x in [low, high] with ``excursion(x) <= limit`` (excursion grows with x), by bisection."""
    if excursion(high) <= limit:
        return high
    for _ in range(25):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if excursion(mid) <= limit else (low, mid)
    return low


def joint_scales(joint: JointParams, m: ProbeMeasurement, vmax: float) -> Scales:
    """One joint's program scales from what its probe measured (module docstring): every
    excursion predicted in proportion to the pressure fraction the part holds by the probe's pump maps."""
    nominal = Scales()
    headroom = math.radians(HEADROOM_DEG)
    room_top = joint.theta_max_rad - headroom - m.theta_mid_rad
    room_bottom = m.theta_mid_rad - (joint.theta_min_rad + headroom)
    room = SAFETY * max(min(room_top, room_bottom), 0.0)  # the steps and the chirp swing both ways
    top = _largest(SWEEP_SAFETY * room_top, lambda r: m.gain_top_rad * _max_fraction(
        m, 0, Scales(sweep_ratio=r, sweep_ratio_bottom=1.0), vmax, 1.0), MIN_SWEEP_RATIO, MAX_SWEEP_RATIO)
    bottom = _largest(SWEEP_SAFETY * room_bottom, lambda r: m.gain_bottom_rad * _max_fraction(
        m, 0, Scales(sweep_ratio=1.0, sweep_ratio_bottom=r), vmax, -1.0), MIN_SWEEP_RATIO, MAX_SWEEP_RATIO)
    steps = _largest(room, lambda x: m.steps_gain_rad * _max_fraction(m, 1, Scales(step_scale=x), vmax), 0.0,
                     nominal.step_scale)
    chirp = _largest(room, lambda x: m.chirp_gain_rad * _max_fraction(m, 2, Scales(chirp_amplitude=x), vmax), 0.0,
                     nominal.chirp_amplitude)
    return Scales(top, steps, chirp, bottom)


def scaled(model: BenchModel, probe: tuple[ProbeMeasurement, ...]) -> tuple[Scales, ...]:
    """Every joint's :func:`joint_scales`."""
    vmax = min(model.hardware.supply_v, V_MAX_V)
    return tuple(joint_scales(joint, m, vmax) for joint, m in zip(model.joints, probe, strict=True))
