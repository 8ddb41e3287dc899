"""The bench loop on the emulator: rate, jitter and latency ``laminate run`` measures.

Run: ``.venv/bin/python bench/firmata_loop.py [SECONDS]``. For each shipped design, starts
``laminate emulate`` and plays the identification program through ``laminate run`` for SECONDS
(default 10), both at real-time priority where the user may, then prints what the run's
``metrics.json`` measured: the loop rate against the board's sampling rate, the period's median,
99th percentile and worst, frames lost, the host's latency from a frame's last byte to its PWM
written, a firmware query's round trip, and what the baud rate alone costs.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LAMINATE = [sys.executable, "-m", "laminate"]
DESIGNS = ("single_joint", "manipulator_3dof")


def measure(design: Path, folder: Path, seconds: float) -> dict:
    program = folder / "program.csv"
    subprocess.run([*LAMINATE, "experiment", str(design), "--kind", "identify", "-o", str(program)], check=True,
                   capture_output=True, cwd=REPO)
    emulator = subprocess.Popen([*LAMINATE, "emulate", str(design), "--realtime"], stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True, cwd=REPO)
    assert emulator.stdout is not None
    try:
        port = emulator.stdout.readline().split()[1]
        subprocess.run([*LAMINATE, "run", str(design), "--port", port, "--program", str(program), "--duration", str(seconds),
                        "--reset-wait", "1.5", "--realtime", "-o", str(folder / "run")], check=True, capture_output=True,
                       cwd=REPO)
    finally:
        emulator.terminate()
        emulator.wait()
    return json.loads((folder / "run" / "metrics.json").read_text())["timing"]


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    print(f"laminate run --program on laminate emulate, {seconds:g} s each")
    print(f"{'design':18s} {'rate Hz':>8s} {'of Hz':>6s} {'period ms med/p99/max':>22s} {'lost':>5s} "
          f"{'host ms med/p99':>16s} {'round trip ms':>14s} {'burst ms':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in DESIGNS:
            folder = Path(tmp) / name
            folder.mkdir()
            t = measure(REPO / "designs" / f"{name}.yaml", folder, seconds)
            p, h = t["period_ms"], t["host_latency_ms"]
            print(f"{name:18s} {t['loop_rate_hz']:8.1f} {1e3 / t['sampling_interval_ms']:6.0f} "
                  f"{p['median']:6.2f} / {p['p99']:5.2f} / {p['max']:5.1f}   {t['missed_frames']:5d} "
                  f"{h['median']:7.2f} / {h['p99']:5.2f} {t['round_trip_ms']['median']:14.1f} "
                  f"{t['wire_ms']['analog_burst']:9.2f}")


if __name__ == "__main__":
    main()
