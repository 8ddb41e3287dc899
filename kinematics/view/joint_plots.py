"""PNG plots of single-joint runs, in the style of thesis Figs. 8, 10 and 12.

The plots ``laminate simulate`` and ``laminate run`` write (tracking, estimate, pump) are drawn
directly (:mod:`drawing.panels`): milliseconds a figure, no plotting library imported. The
studies' figures (Fig. 12's grid, the frequency trend, a comparison) use matplotlib's object API
with the Agg canvas, imported when one is drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from drawing.canvas import Stroke
from drawing.panels import DASHED, DOTTED, Panel, panels_canvas, series
from kinematics.sim.joint import JointRun

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DEG = 180.0 / math.pi
PX_PER_IN = 110  # the figures' resolution: an 8 x 5 in figure is 880 x 550 px
RED, BLUE, GREY, BLACK = "#d62728", "#1f77b4", "#999999", "#000000"
RAIL = Stroke(BLACK, 0.6, DASHED)


def _figure(rows: int, cols: int = 1, size: tuple[float, float] = (8.0, 5.0)) -> tuple[Figure, np.ndarray]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False))
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version string: same bytes on any matplotlib
    return path


def _write(grid: list[list[Panel]], size_in: tuple[float, float], path: Path, title: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    canvas = panels_canvas(grid, (round(size_in[0] * PX_PER_IN), round(size_in[1] * PX_PER_IN)), title or None)
    path.write_bytes(canvas.png())
    return path


def _stiffness_span(run: JointRun, min_span: float = 0.2) -> tuple[float, float] | None:
    """A readable y-span (the stiffness is often constant to 1e-12)."""
    vals = np.concatenate([run.k_des_nm_per_rad, run.k_eq_nm_per_rad])
    vals = vals[np.isfinite(vals)]
    if not vals.size:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    mid, half = 0.5 * (lo + hi), max(0.5 * (hi - lo) * 1.1, 0.5 * min_span)
    return mid - half, mid + half


def _stiffness_limits(ax: object, run: JointRun, min_span: float = 0.2) -> None:
    span = _stiffness_span(run, min_span)
    if span is not None:
        ax.set_ylim(*span)  # type: ignore[attr-defined]


def plot_tracking(run: JointRun, path: Path, title: str = "", stiffness: bool = True) -> Path:
    """Angle (and stiffness) against the reference, like one panel of thesis Fig. 12."""
    t = run.t_s
    grid = [[Panel([series(t, run.theta_des_rad, BLACK, 1.5, label="desired"),
                    series(t, run.theta_rad, RED, 1.2, DASHED, label="joint angle")], "angle (rad)",
                   "" if stiffness else "time (s)")]]
    if stiffness:
        grid.append([Panel([series(t, run.k_des_nm_per_rad, BLACK, 1.5, label="desired"),
                            series(t, run.k_eq_nm_per_rad, BLUE, 1.2, DASHED, label="k_eq = c0 P0 + c1 P1")],
                           "stiffness (N m/rad)", "time (s)", ylim=_stiffness_span(run))])
    return _write(grid, (8.0, 5.5 if stiffness else 3.5), path, title)


def plot_estimation(run: JointRun, path: Path, title: str = "", show_desired: bool = True) -> Path:
    """Ground truth, deterministic estimate (15) and Bayes filter, like thesis Figs. 8 and 10."""
    t = run.t_s
    angles = [series(t, run.theta_des_rad * DEG, GREY, 2.5, label="desired")] if show_desired else []
    angles += [series(t, run.theta_rad * DEG, BLACK, 1.3, label="ground truth"),
               series(t, run.theta_det_rad * DEG, RED, 0.8, DASHED, label="deterministic (15)"),
               series(t, run.theta_filter_rad * DEG, BLUE, 1.0, DOTTED, label="Bayes filter (Alg. 1)")]
    errors = [series(t, (run.theta_det_rad - run.theta_rad) * DEG, RED, 0.6, label="(15) error"),
              series(t, (run.theta_filter_rad - run.theta_rad) * DEG, BLUE, 0.6, label="filter error")]
    return _write([[Panel(angles, "angle (deg)")], [Panel(errors, "estimate error (deg)", "time (s)")]], (8.0, 5.5), path,
                  title)


def plot_pump(run: JointRun, path: Path, title: str = "") -> Path:
    """Pouch pressures (and demands) and pump voltages."""
    t = run.t_s
    pressures = []
    for c, col in ((0, RED), (1, BLUE)):
        pressures.append(series(t, run.pressure_psi[:, c], col, 1.2, label=f"P{c}"))
        if np.isfinite(run.pressure_demand_psi[:, c]).any():
            pressures.append(series(t, run.pressure_demand_psi[:, c], col, 0.8, DOTTED, label=f"P{c} demand"))
    volts = [series(t, run.voltage_v[:, 0], RED, 0.8, label="V0"), series(t, run.voltage_v[:, 1], BLUE, 0.8, label="V1")]
    grid = [[Panel(pressures, "pressure (psi)")],
            [Panel(volts, "pump voltage (V)", "time (s)", hlines=((12.0, RAIL), (0.0, RAIL)))]]
    return _write(grid, (8.0, 5.0), path, title)


def plot_fig12(runs: Sequence[tuple[str, JointRun]], path: Path) -> Path:
    """Thesis Fig. 12 layout: one row per task, angle left, stiffness right."""
    fig, ax = _figure(len(runs), 2, (11.0, 2.3 * len(runs)))
    for i, (label, run) in enumerate(runs):
        a, b = ax[i, 0], ax[i, 1]
        a.plot(run.t_s, run.theta_des_rad, "k-", lw=1.4)
        a.plot(run.t_s, run.theta_rad, "r--", lw=1.1)
        a.set_ylabel("angle (rad)")
        a.set_title(label, fontsize=9, loc="left")
        a.grid(alpha=0.3)
        b.plot(run.t_s, run.k_des_nm_per_rad, "k-", lw=1.4)
        b.plot(run.t_s, run.k_eq_nm_per_rad, "b--", lw=1.1)
        b.set_ylabel("k (N m/rad)")
        _stiffness_limits(b, run)
        b.grid(alpha=0.3)
    ax[-1, 0].set_xlabel("time (s)")
    ax[-1, 1].set_xlabel("time (s)")
    return _save(fig, path)


def plot_trend(freqs_hz: Sequence[float], series: dict[str, Sequence[float | None]], path: Path,
               ylabel: str = "RMS angle error (rad)") -> Path:
    """RMS error against frequency, log scale, one line per controller."""
    fig, ax = _figure(1, 1, (7.0, 4.2))
    a = ax[0, 0]
    markers = "osd^vx"
    for i, (name, vals) in enumerate(series.items()):
        f = [fq for fq, v in zip(freqs_hz, vals, strict=True) if v is not None and v > 0]
        v = [v for v in vals if v is not None and v > 0]
        a.loglog(f, v, marker=markers[i % len(markers)], label=name)
    a.set_xlabel("frequency (Hz)")
    a.set_ylabel(ylabel)
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)
    return _save(fig, path)


def plot_comparison(runs: Sequence[tuple[str, JointRun]], path: Path, title: str = "") -> Path:
    """Several controllers on one reference: angle error and both voltages."""
    fig, ax = _figure(3, 1, (8.5, 7.0))
    first = runs[0][1]
    ax[0, 0].plot(first.t_s, first.theta_des_rad, "k-", lw=2.0, label="desired")
    for name, run in runs:
        ax[0, 0].plot(run.t_s, run.theta_rad, lw=1.0, label=name)
        ax[1, 0].plot(run.t_s, run.theta_rad - run.theta_des_rad, lw=0.9, label=name)
        ax[2, 0].plot(run.t_s, run.voltage_v[:, 0], lw=0.8, label=f"{name} V0")
    ax[0, 0].set_ylabel("angle (rad)")
    ax[1, 0].set_ylabel("angle error (rad)")
    ax[2, 0].set_ylabel("top pump voltage (V)")
    ax[2, 0].axhline(12.0, color="k", lw=0.5, ls="--")
    ax[2, 0].axhline(0.0, color="k", lw=0.5, ls="--")
    ax[2, 0].set_xlabel("time (s)")
    for a in ax[:, 0]:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="upper right")
    if title:
        ax[0, 0].set_title(title)
    return _save(fig, path)
