"""The host loop of ``laminate run``: one pass per frame of the board's analog reports.

Time is the board's: frame k of the run was sampled at ``k`` sampling intervals. Each frame:
counts -> volts, pressures and reference angle (:mod:`kinematics.bench.conditioning`), the
controller bank's step (every joint's estimate, and the controllers' answer or a program's
voltages), the safety checks, voltages capped at the supply and sent as PWM duty. The loop runs at the
sampling interval the board reports at; what it measured is in :class:`Timing`.

Safety. Every way out of :func:`run_loop` (the end, a safety stop, a lost or silent link, Ctrl-C,
SIGTERM, any exception) passes through one ``finally`` that writes 0 to every pump pin. A safety
stop is a joint angle (the reference channel's, else the sensors' estimate (15)) more than the
hardware's ``limit_margin_deg`` outside the joint's limits, or a pouch pressure above the joint's
rated pressure. What the host cannot do: tell a board it has lost touch with anything
(StandardFirmata has no watchdog: the board holds its last PWM when the link drops), so the
README asks for a hardware enable on the pump supply.
"""

from __future__ import annotations

import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from kinematics.bench.conditioning import Conditioning
from kinematics.bench.control import PathTorques, deterministic
from kinematics.bench.link import FIRST_FRAME_EXTRA_S, Frame, LinkLost
from kinematics.bench.program import Program
from kinematics.control.bank import ControllerBank
from kinematics.control.estimation import EstimatorParams
from kinematics.plant.pump import V_MAX_V


class SafetyStop(RuntimeError):
    """A joint or a pouch outside what it is rated for."""


class Terminated(BaseException):
    """SIGTERM, raised in the main thread like KeyboardInterrupt."""


@dataclass(frozen=True)
class Command:
    volts: np.ndarray
    """(n, 2) V"""
    theta_des_rad: np.ndarray
    k_des_nm_per_rad: np.ndarray
    demand_psi: np.ndarray
    theta_hat_rad: np.ndarray
    """the estimate of every joint this step (the bank's)"""


class Board(Protocol):
    """What the loop needs of the board: a :class:`kinematics.bench.link.BoardLink`, or a test's script."""

    def latest_seq(self) -> int: ...

    def frames(self, after: int, timeout_s: float) -> list[Frame]: ...

    def write_duty(self, duty: np.ndarray) -> None: ...

    def all_off(self) -> bool: ...


class CommandSource(Protocol):
    duration_s: float

    def __call__(self, t_s: float, sensor_v: np.ndarray, pressure_psi: np.ndarray) -> Command: ...


class ProgramSource:
    """Plays a voltage program; the bank only estimates (its controller "none")."""

    def __init__(self, program: Program, bank: ControllerBank, weight: Callable[[np.ndarray], np.ndarray]) -> None:
        self.program = program
        self.bank = bank
        self.weight = weight
        self.duration_s = program.duration_s
        self._nan = np.full(program.volts.shape[1], math.nan)

    def __call__(self, t_s: float, sensor_v: np.ndarray, pressure_psi: np.ndarray) -> Command:
        load = self.weight(self.bank.theta_hat_rad)  # the weight where the chain was last estimated to be
        self.bank.step(sensor_v.T, pressure_psi.T, self._nan, self._nan, load)
        volts = self.program.at(t_s)
        return Command(volts, self._nan, self._nan, np.full_like(volts, math.nan), self.bank.theta_hat_rad.copy())


class TaskSource:
    """A reference path (rows every ``dt_s``: angles, stiffnesses, and what the model asks along
    it) tracked by the bank's controllers."""

    def __init__(self, theta_rad: np.ndarray, k_nm_per_rad: np.ndarray, torques: PathTorques, dt_s: float,
                 bank: ControllerBank) -> None:
        self.theta_rad, self.k_nm_per_rad, self.torques, self.dt_s, self.bank = theta_rad, k_nm_per_rad, torques, dt_s, bank
        self.duration_s = (theta_rad.shape[0] - 1) * dt_s

    def __call__(self, t_s: float, sensor_v: np.ndarray, pressure_psi: np.ndarray) -> Command:
        i = min(int(t_s / self.dt_s + 1e-9), self.theta_rad.shape[0] - 1)
        theta, k = self.theta_rad[i], self.k_nm_per_rad[i]
        volts = self.bank.step(sensor_v.T, pressure_psi.T, theta, k, self.torques.tau_nm[i], self.torques.omega_rad_s[i],
                               self.torques.load(i, self.bank.theta_hat_rad))
        return Command(volts.T, theta, k, self.bank.pressure_demand_psi.T.copy(), self.bank.theta_hat_rad.copy())


@dataclass(frozen=True)
class Limits:
    """What the safety checks hold every joint to (rad, psi)."""

    theta_min_rad: np.ndarray
    theta_max_rad: np.ndarray
    margin_rad: float
    rated_psi: np.ndarray
    supply_v: float

    @property
    def volts_cap(self) -> float:
        return min(self.supply_v, V_MAX_V)


@dataclass
class Record:
    """Everything the loop saw and did, one row per frame."""

    t_s: list[float] = field(default_factory=list)
    counts: list[np.ndarray] = field(default_factory=list)
    sensor_v: list[np.ndarray] = field(default_factory=list)
    pressure_psi: list[np.ndarray] = field(default_factory=list)
    reference_rad: list[np.ndarray] = field(default_factory=list)
    estimate_rad: list[np.ndarray] = field(default_factory=list)
    """the bank's estimator's, fed back and checked"""
    deterministic_rad: list[np.ndarray] = field(default_factory=list)
    """eq (15)'s, for the plots"""
    theta_des_rad: list[np.ndarray] = field(default_factory=list)
    k_des_nm_per_rad: list[np.ndarray] = field(default_factory=list)
    volts: list[np.ndarray] = field(default_factory=list)
    demand_psi: list[np.ndarray] = field(default_factory=list)
    received_s: list[float] = field(default_factory=list)
    """host monotonic time each frame completed, s"""
    latency_s: list[float] = field(default_factory=list)
    """frame complete on the host -> its PWM written, s"""
    missed: int = 0
    """frames the board sent that never reached the loop (lost, or dropped from a full queue)"""


@dataclass(frozen=True)
class Outcome:
    record: Record
    stop_reason: str | None
    """None: ran to the end"""
    pumps_zeroed: bool
    """whether the final 0 V left the host"""


def read_frame(conditioning: Conditioning, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(counts (n, 5): sensors, pressures, reference or -1; sensor volts (n, 2); pressures psi
    (n, 2); reference rad (n,), NaN where there is none) of one frame."""
    n = len(conditioning.joints)
    raw = np.full((n, 5), -1, dtype=np.int64)
    ref = np.full(n, math.nan)
    for i, j in enumerate(conditioning.joints):
        raw[i, :4] = counts[[*j.angle, *j.pressure]]
        if j.reference is not None:
            raw[i, 4] = counts[j.reference]
            ref[i] = conditioning.reference_rad(i, float(conditioning.volts(raw[i, 4])))
    volts = conditioning.volts(raw[:, :4])
    return raw, volts[:, :2], conditioning.pressure_psi(volts[:, 2:]), ref


def check_safety(names: tuple[str, ...], limits: Limits, theta_hat: np.ndarray, reference: np.ndarray,
                 pressure: np.ndarray) -> None:
    """Raise SafetyStop for a joint angle past a limit by more than the margin, or a pouch above
    its rated pressure. The angle is the reference channel's where the joint has one (it measures
    the joint; the estimate rests on sensor lines that may not be identified yet), else the
    deterministic estimate (15) from the sensors alone (``theta_hat``): the bank's filters are
    kept inside the joint limits by design, so they could never show a joint past one."""
    lo, hi = limits.theta_min_rad - limits.margin_rad, limits.theta_max_rad + limits.margin_rad
    measured = np.isfinite(reference)
    angle = np.where(measured, reference, theta_hat)
    bad = np.nonzero((angle < lo) | (angle > hi))[0]
    if bad.size:
        i = int(bad[0])
        what = "reference angle" if measured[i] else "estimate"
        raise SafetyStop(f"joint {names[i]!r}: {what} {math.degrees(angle[i]):.1f} deg is outside its limits "
                         f"[{math.degrees(limits.theta_min_rad[i]):.1f}, {math.degrees(limits.theta_max_rad[i]):.1f}] deg "
                         f"by more than {math.degrees(limits.margin_rad):g} deg")
    over = np.argwhere(pressure > limits.rated_psi[:, None])
    if over.size:
        i, side = (int(v) for v in over[0])
        raise SafetyStop(f"joint {names[i]!r}: {('top', 'bottom')[side]} pouch at {pressure[i, side]:.2f} psi, above its "
                         f"rated {limits.rated_psi[i]:.2f} psi")


def _step(link: Board, names: tuple[str, ...], conditioning: Conditioning, estimators: list[EstimatorParams],
          source: CommandSource, limits: Limits, rec: Record, frame: Frame, t: float, send: bool) -> None:
    """One frame: measure, estimate and command, check, (send,) record."""
    raw, sensor_v, pressure, reference = read_frame(conditioning, frame.counts)
    cmd = source(t, sensor_v, pressure)
    theta_hat = cmd.theta_hat_rad
    sensed = deterministic(estimators, sensor_v)
    check_safety(names, limits, sensed, reference, pressure)
    volts = np.clip(cmd.volts, 0.0, limits.volts_cap)
    if send:
        link.write_duty(volts.ravel() / limits.supply_v)
        rec.latency_s.append(time.monotonic() - frame.t_s)
    for store, value in ((rec.counts, raw), (rec.sensor_v, sensor_v), (rec.pressure_psi, pressure),
                         (rec.reference_rad, reference), (rec.estimate_rad, theta_hat),
                         (rec.deterministic_rad, sensed),
                         (rec.theta_des_rad, cmd.theta_des_rad), (rec.k_des_nm_per_rad, cmd.k_des_nm_per_rad),
                         (rec.volts, volts), (rec.demand_psi, cmd.demand_psi)):
        store.append(value)
    rec.t_s.append(t)
    rec.received_s.append(frame.t_s)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated()


def run_loop(link: Board, names: tuple[str, ...], conditioning: Conditioning, estimators: list[EstimatorParams],
             source: CommandSource, limits: Limits, period_s: float, timeout_s: float) -> Outcome:
    """Run ``source`` until its duration is over or something stops it; pumps off on every way out."""
    rec = Record()
    reason: str | None = None
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        pending = link.frames(link.latest_seq(), timeout_s + FIRST_FRAME_EXTRA_S)
        first = pending[0].seq
        done = False
        while not done:
            for k, frame in enumerate(pending):
                # the board's clock: frame k of the run was sampled k intervals after the first
                t = (frame.seq - first) * period_s
                done = t >= source.duration_s
                if done:
                    break
                # frames that came in a bunch all go through the estimator and controller (their
                # states see every sample); only the newest one's answer is sent
                _step(link, names, conditioning, estimators, source, limits, rec, frame, t, send=k == len(pending) - 1)
            if not done:
                seq = pending[-1].seq
                pending = link.frames(seq, timeout_s)
                rec.missed += pending[0].seq - seq - 1
    except SafetyStop as err:
        reason = f"safety stop: {err}"
    except LinkLost as err:
        reason = f"lost the board: {err}"
    except KeyboardInterrupt:
        reason = "interrupted (Ctrl-C)"
    except Terminated:
        reason = "terminated (SIGTERM)"
    finally:
        # a second Ctrl-C or SIGTERM must not cut the pumps' 0 V short
        interrupt = signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        zeroed = link.all_off()
        signal.signal(signal.SIGINT, interrupt)
        signal.signal(signal.SIGTERM, previous)
    return Outcome(rec, reason, zeroed)
