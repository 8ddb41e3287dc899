"""The simulated hardware of every joint of a chain: its two sensors and its two pump-channels
(each joint's own, :mod:`kinematics.sim.design_plant`), as arrays, between which the controller
bank (:mod:`kinematics.control.bank`) runs.

The sensors are (8) with the compression branch and a play operator for hysteresis
(:func:`kinematics.plant.sensors.sensor_voltages`, :func:`kinematics.plant.sensors.play`), the
pump-channels the exact ZOH of (21) with no suction below zero pressure
(:func:`kinematics.plant.pump.zoh_step`): the kernels the single-joint simulator runs.
Pressures in psi.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kinematics.plant.compiled import kernel
from kinematics.plant.pump import DiscretePumpChannel, PumpChannelParams, discretize, zoh_step
from kinematics.plant.sensors import DualSensorParams, play, sensor_voltages

# Columns of the sensor table (one row per joint).
(OFF0, EXT0, COMP0, PLAY0, OFF1, EXT1, COMP1, PLAY1) = range(8)


@dataclass(frozen=True)
class ChainHardware:
    """Every joint's sensors and pump-channels, as the kernels below read them."""

    sensors: np.ndarray
    """n x 8, by the column indices above"""
    noise_std_v: np.ndarray
    """2 x n sensor noise, V"""
    ad: np.ndarray
    """2n x 3 x 3 ZOH transitions over the control period, one per pump-channel (rows 0..n-1 the
    joints' top pumps, n..2n-1 their bottom pumps)"""
    bd: np.ndarray
    """2n x 3"""

    @property
    def n(self) -> int:
        return int(self.sensors.shape[0])

    def draw_noise(self, rng: np.random.Generator, steps: int) -> np.ndarray:
        """(steps, 2, n) sensor noise, V, drawn once per run."""
        return rng.standard_normal((steps, 2, self.n)) * self.noise_std_v


def chain_hardware(sensors: Sequence[DualSensorParams], pumps: Sequence[tuple[PumpChannelParams, PumpChannelParams]],
                   dt_s: float) -> ChainHardware:
    """The hardware of joints with these sensors and (top, bottom) pump-channels, the channels
    discretised over the control period ``dt_s`` (once per distinct channel)."""
    table = np.array([[s.top.offset_v, s.top.slope_extension_v_per_rad, s.top.slope_compression_v_per_rad,
                       s.top.hysteresis_rad, s.bottom.offset_v, s.bottom.slope_extension_v_per_rad,
                       s.bottom.slope_compression_v_per_rad, s.bottom.hysteresis_rad] for s in sensors], dtype=float)
    noise = np.array([[s.top.noise_std_v for s in sensors], [s.bottom.noise_std_v for s in sensors]])
    discrete: dict[PumpChannelParams, DiscretePumpChannel] = {}
    for pair in pumps:
        for p in pair:
            if p not in discrete:
                discrete[p] = discretize(p, dt_s)
    channels = [discrete[pair[side]] for side in (0, 1) for pair in pumps]
    return ChainHardware(table.reshape(len(sensors), 8), noise, np.array([c.ad for c in channels]),
                         np.array([c.bd for c in channels]))


@kernel
def sense(sensors: np.ndarray, play_state: np.ndarray, q: np.ndarray, noise: np.ndarray,
          volts: np.ndarray) -> None:  # pragma: no cover - compiled
    """Every joint's sensor voltages at angles ``q`` (rad) into ``volts`` (2 x n, V), advancing the
    hysteresis state ``play_state`` (2 x n, rad) in place."""
    for i in range(q.shape[0]):
        s = sensors[i]
        h0 = play(play_state[0, i], q[i], s[PLAY0])
        h1 = play(play_state[1, i], q[i], s[PLAY1])
        play_state[0, i] = h0
        play_state[1, i] = h1
        volts[0, i], volts[1, i] = sensor_voltages(h0, h1, s[OFF0], s[EXT0], s[COMP0], s[OFF1], s[EXT1], s[COMP1],
                                                   noise[0, i], noise[1, i])


@kernel
def advance_pumps(ad: np.ndarray, bd: np.ndarray, pumps: np.ndarray,
                  volts: np.ndarray) -> None:  # pragma: no cover - compiled
    """Every pump-channel over one control period at ``volts`` (2 x n, V), each by its own ZOH
    matrices (``ad`` 2n x 3 x 3, ``bd`` 2n x 3): ``pumps`` (3 x 2n: motor torque N m, speed rad/s,
    pouch pressure psi; columns 0..n-1 top, n..2n-1 bottom) in place."""
    n = volts.shape[1]
    for j in range(2 * n):
        u = volts[0, j] if j < n else volts[1, j - n]
        pumps[0, j], pumps[1, j], pumps[2, j] = zoh_step(ad[j], bd[j], pumps[0, j], pumps[1, j], pumps[2, j], u)
