"""``laminate experiment --kind identify``: a voltage program per pump from which every parameter
``laminate identify`` fits is identifiable (docs/model.md §8, "The bench").

Three parts, every joint at once (each joint's own pumps; the fits use every joint's measured
angles, so gravity and coupling between joints are known inputs, not confusion):

1. **Quasi-static antagonistic sweeps** (24 s): top and bottom voltages in opposite phase on slow
   sines about equal voltages (the swing growing over the first half cycle), two cycles while the
   upper level glides from 90 % to 50 % of the supply and the lower one is a quarter of it. The
   ratio P0/P1 sweeps from 1/4 to 4: the static map (5) (its ratio c1/c0 and both limits) and both
   sensors in both regimes (8). Slow enough (12 s a cycle) for the link to stay near equilibrium.
2. **Steps** (20 s): one pump held at mid-supply while the other steps through four levels, then
   the other way round, 2.5 s each. The transients after each step fix (4)'s absolute stiffness
   scale and the damping c_b0, c_b1 (the mix of P0 and P1 differs from step to step); the
   plateaus the steady-state pump map (7).
3. **Chirps** (16 s): both pumps about mid-supply, the top one sweeping 0.1 -> 2 Hz while the
   bottom one sweeps 2 -> 0.1 Hz (uncorrelated at every moment): the pump-channel dynamics
   (18)-(21) of every pump.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinematics.bench.program import Program
from kinematics.plant.pump import V_MAX_V

# Each joint's program can be scaled (:class:`Scales`): the sweep's ratio on each side, the steps'
# size and the chirp's amplitude, from a probe of the robot (:mod:`kinematics.bench.staging`).

PROGRAM_STEP_S = 0.01  # rows every 10 ms: the chirp's top frequency is sampled 50 times a cycle
SWEEP_S = 24.0
SWEEP_CYCLE_S = 12.0
STEPS_S = 20.0
STEP_HOLD_S = 2.5
CHIRP_S = 16.0
DURATION_S = SWEEP_S + STEPS_S + CHIRP_S  # 60 s
# Fractions of the usable voltage (the supply, at most the pumps' 12 V)
# The lower voltage of the sweep is the upper one over this: on a joint with alike pouches and
# pumps, (5) then reaches 60 % of the way from the middle to each limit (a lightly damped link
# swings past its equilibrium: the thesis's joint, at zeta 0.003, by as much as a step moves it).
SWEEP_RATIO = 4.0
SWEEP_HIGH = (0.9, 0.5)
# Each step moves (5) by at most a quarter of the range on the same joint, and a pump by at most
# 45 % of the supply: a pump stepped from rest overshoots its new pressure by up to its size again
# (the zero of (21)). The last level is near the next part's, so no big step follows.
STEP_LEVELS = (0.7, 0.25, 0.55, 0.35)
HOLD = 0.5
CHIRP_MEAN = 0.45
CHIRP_AMPLITUDE = 0.2
CHIRP_HZ = (0.1, 2.0)
# The program starts by easing in over this long: a pump stepped from rest overshoots its steady
# pressure by half (the zero of (21)), which a full-scale start would take past a pouch's rating.
EASE_IN_S = 2.0


@dataclass(frozen=True)
class Scales:
    """How hard the program drives one joint: the sweep's ratio of upper to lower voltage, the
    steps' size as a fraction of the nominal :data:`STEP_LEVELS` about :data:`HOLD`, and the
    chirp's amplitude as a fraction of the usable voltage. The defaults are the nominal program's;
    :mod:`kinematics.bench.staging` scales them from a probe of the robot."""

    sweep_ratio: float = SWEEP_RATIO
    """upper over lower voltage while the top pump leads"""
    step_scale: float = 1.0
    chirp_amplitude: float = CHIRP_AMPLITUDE
    sweep_ratio_bottom: float = SWEEP_RATIO
    """upper over lower voltage while the bottom pump leads"""


def _sweep(t: np.ndarray, vmax: float, ratio_top: float, ratio_bottom: float) -> np.ndarray:
    # the upper level glides from one to the other, so neither pump ever steps
    glide = 0.5 * (1.0 - np.cos(math.pi * np.clip(t / SWEEP_S, 0.0, 1.0)))
    high = (SWEEP_HIGH[0] + (SWEEP_HIGH[1] - SWEEP_HIGH[0]) * glide) * vmax
    # from equal voltages (the joint where it rests), the swing growing over the first half cycle
    # and back to equal at the end: a lightly damped link started off its equilibrium swings to
    # twice the distance, and the next part starts from the middle
    grow = 0.5 * (1.0 - np.cos(math.pi * np.clip(t / (0.5 * SWEEP_CYCLE_S), 0.0, 1.0)))
    swing = np.sin(2.0 * math.pi * t / SWEEP_CYCLE_S)
    low = high / np.where(swing >= 0.0, ratio_top, ratio_bottom)
    s = 0.5 + 0.5 * grow * swing
    return np.stack([low + (high - low) * s, low + (high - low) * (1.0 - s)], axis=-1)


def _steps(t: np.ndarray, vmax: float, scale: float) -> np.ndarray:
    k = np.clip((t // STEP_HOLD_S).astype(int), 0, 2 * len(STEP_LEVELS) - 1)
    level = (HOLD + scale * (np.array(STEP_LEVELS * 2)[k] - HOLD)) * vmax
    hold = np.full_like(t, HOLD * vmax)
    top_steps = k < len(STEP_LEVELS)
    return np.stack([np.where(top_steps, level, hold), np.where(top_steps, hold, level)], axis=-1)


def _chirp(t: np.ndarray, vmax: float, amplitude: float) -> np.ndarray:
    f0, f1 = CHIRP_HZ
    rate = (f1 - f0) / CHIRP_S
    up = 2.0 * math.pi * (f0 * t + 0.5 * rate * t * t)
    down = 2.0 * math.pi * (f1 * t - 0.5 * rate * t * t)
    return CHIRP_MEAN * vmax + amplitude * vmax * np.stack([np.sin(up), np.sin(down)], axis=-1)


def part_of(u_s: np.ndarray) -> np.ndarray:
    """Which part of the nominal program (0 sweeps, 1 steps, 2 chirps) each nominal time is in."""
    return np.where(u_s < SWEEP_S, 0, np.where(u_s < SWEEP_S + STEPS_S, 1, 2))


PARTS = ("sweeps", "steps", "chirps")
PART_ENDS_S = (SWEEP_S, SWEEP_S + STEPS_S, DURATION_S)
"""Where each part ends in the nominal 60 s program (a shorter one scales them alike)."""


def joint_volts(u: np.ndarray, vmax: float, scales: Scales) -> np.ndarray:
    """One joint's (top, bottom) voltages at the nominal program's times ``u`` (no ease-in), V."""
    part = part_of(u)[:, None]
    return np.where(part == 0, _sweep(u, vmax, scales.sweep_ratio, scales.sweep_ratio_bottom),
                    np.where(part == 1, _steps(u - SWEEP_S, vmax, scales.step_scale),
                             _chirp(u - SWEEP_S - STEPS_S, vmax, scales.chirp_amplitude)))


def identification_program(n_joints: int, supply_v: float, duration_s: float = DURATION_S,
                           scales: tuple[Scales, ...] | None = None) -> Program:
    """The program for ``n_joints`` joints (V, (rows, n, 2)), each driven as its ``scales`` say
    (default: every joint the nominal program).

    A shorter ``duration_s`` scales every part alike (each keeps its share of the time)."""
    if not duration_s > 0:
        raise ValueError("the duration must be positive")
    scales = scales if scales is not None else (Scales(),) * n_joints
    vmax = min(supply_v, V_MAX_V)
    t = np.arange(round(duration_s / PROGRAM_STEP_S)) * PROGRAM_STEP_S
    u = t * (DURATION_S / duration_s)  # the nominal program's time
    ease = 0.5 * (1.0 - np.cos(math.pi * np.minimum(u / EASE_IN_S, 1.0)))
    volts = np.stack([joint_volts(u, vmax, s) for s in scales], axis=1)
    volts = np.clip(np.round(volts * ease[:, None, None], 3), 0.0, vmax)
    return Program(t, volts)
