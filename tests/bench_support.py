"""Driving ``laminate emulate`` and ``laminate run`` as a user does, for the bench tests: real
processes, a pseudo-terminal between them, the emulator's state file as the record of the pumps.

The tests wait in multiples of what a run takes on this machine as it is loaded now
(:func:`measure_pace`), never in seconds that hold only on a quiet one: on two cores shared by
half a dozen other jobs a process starts several times slower, and a fresh numba cache adds its
compilation on top.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from conftest import REPO

LAMINATE = [sys.executable, "-m", "laminate"]
# The emulated board boots in 1 s; the host waits this long after opening the port.
RESET_WAIT = ["--reset-wait", "1.5"]


def laminate(*args: object, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*LAMINATE, *map(str, args)], capture_output=True, text=True, cwd=REPO, check=False, **kwargs)


class Emulator:
    """``laminate emulate`` in the background, at real-time priority where the tests may."""

    def __init__(self, design: Path, folder: Path, plant: Path | None = None, *extra: str) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.state_path = folder / "state.json"
        self.log = (folder / "emulator.err").open("w")
        args = [*LAMINATE, "emulate", str(design), "--state", str(self.state_path), "--realtime", *extra]
        if plant is not None:
            args += ["--plant", str(plant)]
        self.process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=self.log, text=True, cwd=REPO)
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        assert line.startswith("port: /dev/pts/"), line
        self.port = line.split()[1]

    def state(self) -> dict:
        return json.loads(self.state_path.read_text())

    def pump_values(self) -> dict[str, int]:
        return {pin: entry["value"] for pin, entry in self.state()["pumps"].items()}

    def wait_for(self, condition, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                if condition(self.state()):
                    return True
            except (OSError, ValueError):
                pass
            time.sleep(0.05)
        return False

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()


def start_run(design: Path, port: str, out: Path, *args: object) -> subprocess.Popen:
    """``laminate run`` in the background (stdout and stderr to files beside its output)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    err = (out.parent / f"{out.name}.err").open("w")
    report = (out.parent / f"{out.name}.out").open("w")
    return subprocess.Popen([*LAMINATE, "run", str(design), "--port", port, *RESET_WAIT, "--realtime", "-o", str(out),
                             *map(str, args)], stdout=report, stderr=err, text=True, cwd=REPO,
                            env={**os.environ, "COLUMNS": "200"})


def run_stderr(out: Path) -> str:
    return (out.parent / f"{out.name}.err").read_text()


def run_stdout(out: Path) -> str:
    """The run's report (its errors and warnings are in :func:`run_stderr`)."""
    return (out.parent / f"{out.name}.out").read_text()


def pumps_running(state: dict) -> bool:
    return any(entry["value"] > 0 for entry in state["pumps"].values())


def pumps_off(state: dict) -> bool:
    return all(entry["value"] == 0 and entry["volts"] == 0.0 for entry in state["pumps"].values())


# How many whole runs' time a scenario may take on top of its own real time, per run started at
# once (they share the cores): a generous guard against a hang, not a speed requirement.
PACE_SLACK = 4.0
PACE_PROGRAM_S = 0.5


@dataclass(frozen=True)
class Pace:
    """How long this machine, as loaded now, takes for one whole ``laminate run`` (start, connect,
    compile or load the kernels, a short program, write the log and plots, exit), s."""

    run_s: float

    def timeout(self, real_time_s: float, parallel: int = 1) -> float:
        """A wait for something that takes ``real_time_s`` of real time once the run is going,
        with ``parallel`` runs started together: that time plus :data:`PACE_SLACK` runs' worth
        for each of them."""
        return real_time_s + PACE_SLACK * parallel * self.run_s


def measure_pace(design: Path, program: Path, folder: Path) -> Pace:
    """Time one whole ``laminate run --program`` of :data:`PACE_PROGRAM_S` on its own emulator
    (which also fills numba's cache for the runs that follow)."""
    emulator = Emulator(design, folder / "emulator")
    begin = time.monotonic()
    run = start_run(design, emulator.port, folder / "run", "--program", program, "--duration", PACE_PROGRAM_S)
    try:
        code = run.wait(timeout=900)  # a hang guard only
        seconds = time.monotonic() - begin
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
        emulator.close()
    assert code == 0, run_stderr(folder / "run")
    return Pace(seconds)
