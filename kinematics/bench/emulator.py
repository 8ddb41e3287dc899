"""``laminate emulate``: a virtual Arduino on a pseudo-terminal, running StandardFirmata
(:mod:`kinematics.bench.firmata_device`) with the simulated plant behind it
(:mod:`kinematics.bench.virtual_plant`), in real time.

Timing. The plant advances in 1 ms steps tied to the wall clock (a late loop catches up, so
plant time never drifts from real time by more than one step on average). ``millis()`` counts
from the board's last reset; the sketch's loop samples the analog inputs when more than the
sampling interval has passed. Bytes cross the link at the baud rate in both directions (8N1, 10
bits a byte): the replies queue and leave at ``baud / 10`` bytes a second, the host's bytes
reach the parser no faster.

The board as a real one behaves: opening the port resets it (the auto-reset of an Arduino's
USB serial: every pin back to its default, PWM off), it boots for :data:`BOOT_S` ignoring input,
then sends its version and firmware. Closing the port does not reset it: it holds its last PWM
and the plant runs on. StandardFirmata has no watchdog.

The state file (``--state``) records, as JSON, the last value written to every pump pin and the
voltage it puts on its pump, whether a host is connected and the plant time; it is rewritten
(atomically, from a thread of its own) when a pump's value changes, at most every
:data:`STATE_EVERY_S`, and on exit.
"""

from __future__ import annotations

import json
import os
import select
import signal
import threading
import time
import tty
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinematics.bench.conditioning import Conditioning
from kinematics.bench.firmata_device import StandardFirmata
from kinematics.bench.virtual_plant import PLANT_DT_S, VirtualPlant
from laminate.design.hardware import BITS_PER_BYTE_ON_WIRE, BoardPins

# The board's start after a reset: the bootloader's wait for an upload, then setup(). A real
# Mega also blinks its version for ~2 s (Firmata.begin); 1 s keeps tests short and stays inside
# the host's reset wait.
BOOT_S = 1.0
STATE_EVERY_S = 0.02
# Catch up at most this much plant time in one go; beyond it (a stalled machine) the plant skips
# ahead and says so rather than racing through seconds of dynamics.
MAX_CATCH_UP_S = 0.5


class StateWriter:
    """Writes the state file from its own thread, so a slow disk never stalls the board's clock;
    the newest document wins, each written atomically (a temporary file renamed over it)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._pending: str | None = None
        self._cond = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name="state-writer", daemon=True)
        self._thread.start()

    def submit(self, text: str) -> None:
        with self._cond:
            self._pending = text
            self._cond.notify()

    def _write(self, text: str) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.path)

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._closed:
                    self._cond.wait()
                text, self._pending = self._pending, None
                closed = self._closed
            if text is not None:
                self._write(text)
            if closed and text is None:
                return

    def close(self) -> None:
        """Write the last document and stop."""
        with self._cond:
            self._closed = True
            self._cond.notify()
        self._thread.join(timeout=5.0)


@dataclass
class LinkState:
    """The emulated USB serial link."""

    connected: bool = False
    booted_at_s: float | None = None
    """plant time the board's setup() ran, None while booting"""
    reset_at_s: float = 0.0
    rx: deque = None  # type: ignore[assignment]
    """(time the byte reaches the parser, byte)"""
    rx_free_s: float = 0.0
    tx_budget: float = 0.0
    silent: bool = False

    def __post_init__(self) -> None:
        self.rx = deque()


class Emulator:
    """One virtual board: ``run()`` until :meth:`stop`."""

    def __init__(self, board: BoardPins, plant: VirtualPlant, conditioning: Conditioning, baud: int, supply_v: float,
                 state_path: Path | None = None, silent_after_s: float | None = None,
                 say: Callable[[str], None] = print) -> None:
        self.device = StandardFirmata(board, plant.read_adc)
        self.plant = plant
        self.conditioning = conditioning
        self.byte_s = BITS_PER_BYTE_ON_WIRE / baud
        self.supply_v = supply_v
        self.state_path = state_path
        self.silent_after_s = silent_after_s
        self.say = say
        self.link = LinkState()
        self.t_s = 0.0
        self._running = True
        self._pump_pins = [p for j in conditioning.joints for p in j.pumps]
        self._last_state: tuple | None = None
        self._state_writer = StateWriter(state_path) if state_path is not None else None
        self._state_written_s = -1.0
        master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        os.close(slave)  # holding it would hide the host's open and close (POLLHUP)
        os.set_blocking(master, False)
        self._master = master

    def stop(self, *_: object) -> None:
        self._running = False

    def pump_volts(self) -> np.ndarray:
        """(n, 2) voltage each pump sees: its pin's duty times the supply, V."""
        duty = [self.device.pwm_duty(p) for p in self._pump_pins]
        return (np.array(duty) * self.supply_v).reshape(-1, 2)

    def run(self) -> None:
        signal.signal(signal.SIGTERM, self.stop)
        signal.signal(signal.SIGINT, self.stop)
        poller = select.poll()
        poller.register(self._master, select.POLLIN)
        start = time.monotonic()
        try:
            while self._running:
                wait = self.t_s + PLANT_DT_S - (time.monotonic() - start)
                events = poller.poll(max(0.0, wait) * 1e3)
                hangup = any(ev & select.POLLHUP for _, ev in events)
                if hangup and wait > 0:
                    time.sleep(wait)  # no host: poll reports the hang-up at once, so wait out the tick
                self._connection(not hangup)
                if self.link.connected and any(ev & select.POLLIN for _, ev in events):
                    self._receive(time.monotonic() - start)
                now = time.monotonic() - start
                if now - self.t_s > MAX_CATCH_UP_S:
                    self.say(f"emulator: the machine stalled for {now - self.t_s:.2f} s at t = {self.t_s:.3f} s; "
                             "the plant skips ahead")
                    self.t_s = now - PLANT_DT_S
                while self.t_s + PLANT_DT_S <= now:
                    self._tick()
        finally:
            self._write_state(force=True)
            if self._state_writer is not None:
                self._state_writer.close()
            os.close(self._master)

    # --- the link ---------------------------------------------------------------------------

    def _connection(self, connected: bool) -> None:
        link = self.link
        if connected and not link.connected:
            # the auto-reset: DTR pulses the reset line when the host opens the port
            link.connected, link.booted_at_s, link.reset_at_s, link.silent = True, None, self.t_s, False
            link.rx.clear()
            # every pin high-impedance (pumps off) until setup() runs
            self.device = StandardFirmata(self.device.board, self.device.read_adc)
            self.say(f"emulator: host connected at t = {self.t_s:.3f} s; board reset")
            self._write_state(force=True)
        elif not connected and link.connected:
            link.connected = False
            link.rx.clear()
            self.say(f"emulator: host disconnected at t = {self.t_s:.3f} s; the board holds its outputs")
            self._write_state(force=True)

    def _receive(self, now_s: float) -> None:
        try:
            data = os.read(self._master, 4096)
        except (BlockingIOError, OSError):
            return
        link = self.link
        for byte in data:
            link.rx_free_s = max(link.rx_free_s, now_s) + self.byte_s
            link.rx.append((link.rx_free_s, byte))

    def _tick(self) -> None:
        link, device = self.link, self.device
        if link.connected and link.booted_at_s is None and self.t_s - link.reset_at_s >= BOOT_S:
            link.booted_at_s = self.t_s
            device.boot()
        booted_at_s = link.booted_at_s if link.connected else None
        booted = booted_at_s is not None
        arrived = bytearray()
        while link.rx and link.rx[0][0] <= self.t_s:
            arrived.append(link.rx.popleft()[1])
        if booted and arrived:
            device.feed(bytes(arrived))
        self.plant.step(self.pump_volts())
        self.t_s += PLANT_DT_S
        if booted_at_s is not None:
            device.loop(round((self.t_s - booted_at_s) * 1e3))
            if self.silent_after_s is not None and self.t_s - booted_at_s >= self.silent_after_s and not link.silent:
                link.silent = True
                self.say(f"emulator: the board stops sending at t = {self.t_s:.3f} s (--silent-after)")
            self._transmit()
        self._write_state()

    def _transmit(self) -> None:
        link, out = self.link, self.device.out
        if link.silent:
            out.clear()
            return
        link.tx_budget = min(link.tx_budget + PLANT_DT_S / self.byte_s, max(1.0, float(len(out))))
        n = int(link.tx_budget)
        if n <= 0 or not out:
            return
        try:
            sent = os.write(self._master, bytes(out[:n]))
        except (BlockingIOError, OSError):
            sent = n  # the host is not reading: the bytes are lost, as from a USB serial chip
        del out[:sent]
        link.tx_budget -= sent

    # --- the record of the pump pins ------------------------------------------------------

    def _write_state(self, force: bool = False) -> None:
        if self._state_writer is None:
            return
        values = tuple(self.device.state[p] if self.device.mode[p] in (1, 3) else 0 for p in self._pump_pins)
        record = (values, self.link.connected)
        if not force and (record == self._last_state or self.t_s - self._state_written_s < STATE_EVERY_S):
            return
        volts = self.pump_volts().ravel()
        document = {
            "t_s": round(self.t_s, 4),
            "connected": self.link.connected,
            "pumps": {str(p): {"value": v, "mode": self.device.mode[p], "volts": round(float(u), 4)}
                      for p, v, u in zip(self._pump_pins, values, volts, strict=True)},
        }
        self._state_writer.submit(json.dumps(document, sort_keys=True) + "\n")
        self._last_state = record
        self._state_written_s = self.t_s
