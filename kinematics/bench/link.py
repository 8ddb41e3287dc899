"""The host's side of the link: pyFirmata2 talking to an unmodified StandardFirmata.

pyFirmata2 (PyPI ``pyFirmata2``) owns the protocol: it opens the port, waits out the board's
auto-reset, sets pin modes, the sampling interval and analog reporting, and calls back from its
reader thread with each analog report. The board is set up from pyFirmata2's fixed layout of the
board (its ``BOARDS``), not its capability query: against StandardFirmata 2.5, whose digital
pins also list INPUT_PULLUP, pyFirmata2's parser of the capability response finds no digital
pins at all. A *frame* is one sampling interval's reports: StandardFirmata sends the channels in
ascending order, so the highest channel's report completes it.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from laminate.design.hardware import ADC_FULL_SCALE_COUNTS, Hardware

# pyFirmata2's layout names for our boards
LAYOUTS = {"arduino_mega": "arduino_mega", "arduino_uno": "arduino"}
# Frames kept for a loop that fell behind (a second at 250 Hz); older ones are gone.
QUEUE_FRAMES = 256
# The board's first report may take this much longer than the link timeout: after the reset wait
# it still has to see the reporting requests.
FIRST_FRAME_EXTRA_S = 2.0


class LinkLost(RuntimeError):
    """No frame within the timeout: the cable, the board or the host's serial stack is gone."""


@dataclass(frozen=True)
class Frame:
    counts: np.ndarray
    """ADC counts by analog channel (-1: never reported)"""
    t_s: float
    """host monotonic time the frame completed, s"""
    seq: int


class BoardLink:
    """An open StandardFirmata board with the hardware section's inputs reporting and pump pins
    in PWM mode."""

    def __init__(self, port: str, hw: Hardware, pump_pins: list[int], reset_wait_s: float) -> None:
        import pyfirmata2
        from pyfirmata2 import pyfirmata2 as core

        # the library's wait after opening the port for the auto-reset (a module constant it
        # reads at each connection)
        core.BOARD_SETUP_WAIT_TIME = reset_wait_s
        self.hw = hw
        self._cond = threading.Condition()
        self._counts = np.full(hw.pins.analog_count, -1, dtype=np.int64)
        self._frames: deque[Frame] = deque(maxlen=QUEUE_FRAMES)
        self._seq = 0
        self.board = pyfirmata2.Board(port, pyfirmata2.BOARDS[LAYOUTS[hw.board]], baudrate=hw.baud)
        self.pumps = [self.board.get_pin(f"d:{p}:p") for p in pump_pins]
        channels = hw.analog_channels()
        last = max(channels)
        for ch in channels:
            pin = self.board.analog[ch]
            pin.register_callback(self._on_last(ch) if ch == last else self._on_value(ch))
            pin.enable_reporting()
        self.board.samplingOn(hw.sampling_interval_ms)
        self.firmware = self.board.firmware
        self.firmware_version = self.board.firmware_version

    def _on_value(self, channel: int) -> Callable[[float], None]:
        def store(value: float) -> None:
            self._counts[channel] = round(value * ADC_FULL_SCALE_COUNTS)
        return store

    def _on_last(self, channel: int) -> Callable[[float], None]:
        def complete(value: float) -> None:
            now = time.monotonic()
            with self._cond:
                self._counts[channel] = round(value * ADC_FULL_SCALE_COUNTS)
                self._seq += 1
                self._frames.append(Frame(self._counts.copy(), now, self._seq))
                self._cond.notify_all()
        return complete

    def reader_thread_ids(self) -> tuple[int, ...]:
        """Linux thread id of the library's reader thread (none before it runs)."""
        tid = getattr(self.board.samplerThread, "native_id", None)
        return (tid,) if tid else ()

    def latest_seq(self) -> int:
        """The sequence number of the newest frame so far (0: none yet)."""
        with self._cond:
            return self._seq

    def frames(self, after: int, timeout_s: float) -> list[Frame]:
        """Every frame newer than sequence number ``after``, oldest first (frames that came in a
        bunch, as they do when the host was busy, are all there); LinkLost after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not self._frames or self._frames[-1].seq <= after:
                left = deadline - time.monotonic()
                if left <= 0 or not self._cond.wait(left):  # noqa: SIM102 - waited: then look again at what came
                    if not self._frames or self._frames[-1].seq <= after:
                        raise LinkLost(f"no report from the board for {timeout_s * 1e3:.0f} ms")
            return [f for f in self._frames if f.seq > after]

    def write_duty(self, duty: np.ndarray) -> None:
        """PWM duty (0..1) of each pump pin, in ``pump_pins`` order; LinkLost if the port is gone
        (a board unplugged between two frames fails the write before the frames stop)."""
        try:
            for pin, d in zip(self.pumps, duty, strict=True):
                pin.write(float(d))
        except OSError as err:  # pyserial's SerialException is an OSError
            raise LinkLost(f"writing to the board failed: {err}") from err

    def all_off(self) -> bool:
        """Every pump pin to 0 (sent even if the library thinks it is there already). Whether the
        bytes left the host; a dead link cannot be told anything."""
        ok = True
        for pin in self.pumps:
            try:
                pin.value = None  # the library skips a write of the value it last wrote
                pin.write(0.0)
            except Exception:  # noqa: BLE001 - the link is gone; keep trying the other pins
                ok = False
        return ok

    def round_trip_s(self, probes: int = 10, timeout_s: float = 0.5) -> list[float]:
        """Round trips of a firmware query (3 bytes out, the firmware report back), s."""
        from pyfirmata2 import pyfirmata2 as core

        got = threading.Event()

        def handler(*data: int) -> None:
            got.set()

        self.board.add_cmd_handler(core.REPORT_FIRMWARE, handler)
        out = []
        for _ in range(probes):
            got.clear()
            start = time.monotonic()
            self.board.send_sysex(core.REPORT_FIRMWARE, [])
            if got.wait(timeout_s):
                out.append(time.monotonic() - start)
        return out

    def close(self) -> None:
        try:
            self.board.exit()
        except Exception:  # noqa: BLE001 - closing a dead link: nothing left to tell the board
            for pin in self.board.analog:
                pin.reporting = False  # or the library's own finaliser tries again, and says so
            self.board.sp.close()
