"""``log.csv`` of ``laminate run``: one row per frame, written by the run and read by
``laminate identify``.

Columns: ``t_s``, then per joint ``<j>_counts_{s_top,s_bottom,p_top,p_bottom}`` (raw ADC counts of
the angle and pressure sensors), ``<j>_vs_{top,bottom}_v`` (sensor volts of eq (8)),
``<j>_p_{top,bottom}_psi``, ``<j>_counts_ref`` and ``<j>_ref_rad`` (only for a joint with a
reference channel), ``<j>_est_rad`` (Bayes estimate), ``<j>_des_rad`` and
``<j>_k_des_nm_per_rad`` (empty when playing a program), ``<j>_v_{top,bottom}_v`` (the pump
voltages sent after this frame, held until the next).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from laminate.design.errors import DesignError, Problem


def columns(names: tuple[str, ...], has_reference: tuple[bool, ...]) -> list[str]:
    out = ["t_s"]
    for name, ref in zip(names, has_reference, strict=True):
        out += [f"{name}_counts_s_top", f"{name}_counts_s_bottom", f"{name}_counts_p_top", f"{name}_counts_p_bottom"]
        out += [f"{name}_vs_top_v", f"{name}_vs_bottom_v", f"{name}_p_top_psi", f"{name}_p_bottom_psi"]
        if ref:
            out += [f"{name}_counts_ref", f"{name}_ref_rad"]
        out += [f"{name}_est_rad", f"{name}_des_rad", f"{name}_k_des_nm_per_rad", f"{name}_v_top_v", f"{name}_v_bottom_v"]
    return out


@dataclass(frozen=True)
class Log:
    """A log as arrays (rows T, joints n)."""

    names: tuple[str, ...]
    t_s: np.ndarray
    counts: np.ndarray
    """(T, n, 5): sensors top, bottom, pressures top, bottom, reference (-1: none)"""
    sensor_v: np.ndarray
    """(T, n, 2)"""
    pressure_psi: np.ndarray
    reference_rad: np.ndarray
    """(T, n); NaN for a joint without a reference channel"""
    estimate_rad: np.ndarray
    theta_des_rad: np.ndarray
    k_des_nm_per_rad: np.ndarray
    volts: np.ndarray
    """(T, n, 2)"""

    @property
    def has_reference(self) -> tuple[bool, ...]:
        return tuple(bool(np.isfinite(self.reference_rad[:, i]).any()) for i in range(len(self.names)))


def _cell(value: float, digits: int) -> str:
    return "" if not math.isfinite(value) else f"{value:.{digits}f}"


def log_text(log: Log) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    ref = log.has_reference
    writer.writerow(columns(log.names, ref))
    for k, t in enumerate(log.t_s):
        row = [f"{t:.4f}"]
        for i in range(len(log.names)):
            c = log.counts[k, i]
            row += [str(int(v)) for v in c[:4]]
            row += [_cell(v, 5) for v in (*log.sensor_v[k, i], *log.pressure_psi[k, i])]
            if ref[i]:
                row += [str(int(c[4])), _cell(log.reference_rad[k, i], 6)]
            row += [_cell(log.estimate_rad[k, i], 6), _cell(log.theta_des_rad[k, i], 6), _cell(log.k_des_nm_per_rad[k, i], 6),
                    _cell(log.volts[k, i, 0], 4), _cell(log.volts[k, i, 1], 4)]
        writer.writerow(row)
    return out.getvalue()


def read_log(path: Path, names: tuple[str, ...]) -> Log:
    """Read a ``log.csv`` of the design whose joints are ``names``. Raises DesignError."""
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise DesignError(Problem(f"cannot read the log: {getattr(err, 'strerror', None) or err}"), file) from None
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if not header or header[0] != "t_s":
        raise DesignError(Problem("not a laminate run log: its first column must be t_s", line=1), file)
    index = {c: i for i, c in enumerate(header)}
    ref = tuple(f"{n}_ref_rad" in index for n in names)
    missing = [c for c in columns(names, ref) if c not in index]
    if missing:
        raise DesignError(Problem(f"missing column(s) {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}: "
                                  f"is this a log of this design (joints {', '.join(names)})?", line=1), file)
    rows = []
    for number, row in enumerate(reader, start=2):
        try:
            rows.append([float(v) if v != "" else math.nan for v in row])
        except ValueError:
            raise DesignError(Problem("a value is not a number", line=number), file) from None
        if len(row) != len(header):
            raise DesignError(Problem(f"{len(row)} values for {len(header)} columns", line=number), file)
    if len(rows) < 10:
        raise DesignError(Problem(f"only {len(rows)} rows: too short to identify anything"), file)
    data = np.array(rows)
    col = lambda c: data[:, index[c]]  # noqa: E731
    n, T = len(names), len(rows)
    counts = np.full((T, n, 5), -1.0)
    stack = lambda keys: np.stack([np.stack([col(f"{name}_{k}") for k in keys], axis=-1) for name in names], axis=1)  # noqa: E731
    counts[:, :, :4] = stack(["counts_s_top", "counts_s_bottom", "counts_p_top", "counts_p_bottom"])
    reference = np.full((T, n), math.nan)
    for i, name in enumerate(names):
        if ref[i]:
            counts[:, i, 4] = col(f"{name}_counts_ref")
            reference[:, i] = col(f"{name}_ref_rad")
    one = lambda key: np.stack([col(f"{name}_{key}") for name in names], axis=1)  # noqa: E731
    return Log(names, col("t_s"), counts, stack(["vs_top_v", "vs_bottom_v"]), stack(["p_top_psi", "p_bottom_psi"]), reference,
               one("est_rad"), one("des_rad"), one("k_des_nm_per_rad"), stack(["v_top_v", "v_bottom_v"]))


def log_of(names: tuple[str, ...], record: object) -> Log:
    """The arrays of a :class:`kinematics.bench.runner.Record`."""
    r = record
    n = len(names)
    empty = lambda *shape: np.zeros((0, n, *shape))  # noqa: E731
    arr = lambda xs, *shape: np.array(xs, dtype=float) if xs else empty(*shape)  # noqa: E731
    return Log(names, np.array(r.t_s, dtype=float), arr(r.counts, 5), arr(r.sensor_v, 2), arr(r.pressure_psi, 2),  # type: ignore[attr-defined]
               arr(r.reference_rad).reshape(-1, n), arr(r.estimate_rad).reshape(-1, n),  # type: ignore[attr-defined]
               arr(r.theta_des_rad).reshape(-1, n), arr(r.k_des_nm_per_rad).reshape(-1, n), arr(r.volts, 2))  # type: ignore[attr-defined]
