"""Voltage programs: what ``laminate experiment`` writes and ``laminate run --program`` plays.

A CSV file: a first line ``# laminate experiment ...`` saying how it was made, a header
``t_s,<joint>_v_top_v,<joint>_v_bottom_v,...`` naming every joint of the design, then rows of
pump voltages held from their ``t_s`` until the next row's (the last row holds to the end).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from laminate.design.errors import DesignError, Problem

STAMP = "# laminate experiment"


def voltage_columns(names: tuple[str, ...] | list[str]) -> list[str]:
    return [f"{n}_v_{side}_v" for n in names for side in ("top", "bottom")]


@dataclass(frozen=True)
class Program:
    t_s: np.ndarray
    volts: np.ndarray
    """(rows, n, 2): top, bottom per joint, V"""

    @property
    def duration_s(self) -> float:
        step = float(self.t_s[1] - self.t_s[0]) if self.t_s.size > 1 else 0.0
        return float(self.t_s[-1]) + step

    def at(self, t_s: float) -> np.ndarray:
        """The voltages held at ``t_s`` ((n, 2), V)."""
        i = int(np.searchsorted(self.t_s, t_s + 1e-9, side="right")) - 1
        return self.volts[max(i, 0)]


def program_text(program: Program, names: tuple[str, ...], stamp: str) -> str:
    out = io.StringIO()
    out.write(f"{STAMP} {stamp}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["t_s", *voltage_columns(names)])
    for t, row in zip(program.t_s, program.volts.reshape(len(program.t_s), -1), strict=True):
        writer.writerow([f"{t:.3f}", *(f"{v:.3f}" for v in row)])
    return out.getvalue()


def read_program(path: Path, names: tuple[str, ...], supply_v: float) -> Program:
    """Read a program for the design's joints ``names``. Raises DesignError with the line."""
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise DesignError(Problem(f"cannot read the program: {getattr(err, 'strerror', None) or err}"), file) from None
    lines = text.splitlines()
    body = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.startswith("#")]
    if not body:
        raise DesignError(Problem("the program is empty: it needs a header t_s,<joint>_v_top_v,... and rows"), file)
    header_line, header = body[0]
    columns = [c.strip() for c in header.split(",")]
    wanted = ["t_s", *voltage_columns(names)]
    missing = [c for c in wanted if c not in columns]
    if missing:
        raise DesignError(Problem(f"missing column(s) {', '.join(missing)}; the design's joints are {', '.join(names)}",
                                  line=header_line), file)
    index = [columns.index(c) for c in wanted]
    times: list[float] = []
    rows: list[list[float]] = []
    for number, line in body[1:]:
        cells = line.split(",")
        try:
            values = [float(cells[i]) for i in index]
        except (ValueError, IndexError):
            raise DesignError(Problem(f"row {line.strip()!r} is not {len(columns)} numbers", line=number), file) from None
        t, volts = values[0], values[1:]
        if not all(math.isfinite(v) for v in values):
            raise DesignError(Problem("values must be finite numbers", line=number), file)
        if times and t <= times[-1]:
            raise DesignError(Problem(f"t_s must increase: {t:g} s after {times[-1]:g} s", line=number), file)
        bad = [v for v in volts if not 0.0 <= v <= supply_v]
        if bad:
            raise DesignError(Problem(f"pump voltage {bad[0]:g} V outside [0, {supply_v:g}] V (the hardware's supply_v)",
                                      line=number), file)
        times.append(t)
        rows.append(volts)
    if not rows:
        raise DesignError(Problem("the program has a header but no rows", line=header_line), file)
    return Program(np.array(times), np.array(rows).reshape(len(rows), len(names), 2))
