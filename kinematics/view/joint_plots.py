"""PNG plots of single-joint runs, in the style of thesis Figs. 8, 10 and 12.

Uses matplotlib's object API with the Agg canvas only (no pyplot, no display needed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from kinematics.sim.joint import JointRun

DEG = 180.0 / math.pi


def _figure(rows: int, cols: int = 1, size: tuple[float, float] = (8.0, 5.0)) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=size, constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False))
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version string: same bytes on any matplotlib
    return path


def _stiffness_limits(ax: object, run: JointRun, min_span: float = 0.2) -> None:
    """Keep a readable y-span (the stiffness is often constant to 1e-12)."""
    vals = np.concatenate([run.k_des_nm_per_rad, run.k_eq_nm_per_rad])
    vals = vals[np.isfinite(vals)]
    if vals.size:
        lo, hi = float(vals.min()), float(vals.max())
        mid = 0.5 * (lo + hi)
        half = max(0.5 * (hi - lo) * 1.1, 0.5 * min_span)
        ax.set_ylim(mid - half, mid + half)  # type: ignore[attr-defined]


def plot_tracking(run: JointRun, path: Path, title: str = "", stiffness: bool = True) -> Path:
    """Angle (and stiffness) against the reference, like one panel of thesis Fig. 12."""
    fig, ax = _figure(2 if stiffness else 1, 1, (8.0, 5.5 if stiffness else 3.5))
    a = ax[0, 0]
    a.plot(run.t_s, run.theta_des_rad, "k-", lw=1.5, label="desired")
    a.plot(run.t_s, run.theta_rad, "r--", lw=1.2, label="joint angle")
    a.set_ylabel("angle (rad)")
    a.legend(loc="upper right", fontsize=8)
    a.grid(alpha=0.3)
    if title:
        a.set_title(title)
    if stiffness:
        b = ax[1, 0]
        b.plot(run.t_s, run.k_des_nm_per_rad, "k-", lw=1.5, label="desired")
        b.plot(run.t_s, run.k_eq_nm_per_rad, "b--", lw=1.2, label="k_eq = c0 P0 + c1 P1")
        b.set_ylabel("stiffness (N m/rad)")
        _stiffness_limits(b, run)
        b.legend(loc="lower right", fontsize=8)
        b.grid(alpha=0.3)
    ax[-1, 0].set_xlabel("time (s)")
    return _save(fig, path)


def plot_estimation(run: JointRun, path: Path, title: str = "", show_desired: bool = True) -> Path:
    """Ground truth, deterministic estimate (15) and Bayes filter, like thesis Figs. 8 and 10."""
    fig, ax = _figure(2, 1, (8.0, 5.5))
    a = ax[0, 0]
    if show_desired:
        a.plot(run.t_s, run.theta_des_rad * DEG, color="0.6", lw=2.5, label="desired")
    a.plot(run.t_s, run.theta_rad * DEG, "k-", lw=1.3, label="ground truth")
    a.plot(run.t_s, run.theta_det_rad * DEG, "r--", lw=0.8, label="deterministic (15)")
    a.plot(run.t_s, run.theta_filter_rad * DEG, "b:", lw=1.0, label="Bayes filter (Alg. 1)")
    a.set_ylabel("angle (deg)")
    a.legend(loc="upper right", fontsize=8)
    a.grid(alpha=0.3)
    if title:
        a.set_title(title)
    b = ax[1, 0]
    b.plot(run.t_s, (run.theta_det_rad - run.theta_rad) * DEG, "r-", lw=0.6, label="(15) error")
    b.plot(run.t_s, (run.theta_filter_rad - run.theta_rad) * DEG, "b-", lw=0.6, label="filter error")
    b.set_ylabel("estimate error (deg)")
    b.set_xlabel("time (s)")
    b.legend(loc="upper right", fontsize=8)
    b.grid(alpha=0.3)
    return _save(fig, path)


def plot_pump(run: JointRun, path: Path, title: str = "") -> Path:
    """Pouch pressures (and demands) and pump voltages."""
    fig, ax = _figure(2, 1, (8.0, 5.0))
    a = ax[0, 0]
    for c, col in ((0, "tab:red"), (1, "tab:blue")):
        a.plot(run.t_s, run.pressure_psi[:, c], color=col, lw=1.2, label=f"P{c}")
        if np.isfinite(run.pressure_demand_psi[:, c]).any():
            a.plot(run.t_s, run.pressure_demand_psi[:, c], color=col, lw=0.8, ls=":", label=f"P{c} demand")
    a.set_ylabel("pressure (psi)")
    a.legend(loc="upper right", fontsize=8)
    a.grid(alpha=0.3)
    if title:
        a.set_title(title)
    b = ax[1, 0]
    b.plot(run.t_s, run.voltage_v[:, 0], color="tab:red", lw=0.8, label="V0")
    b.plot(run.t_s, run.voltage_v[:, 1], color="tab:blue", lw=0.8, label="V1")
    b.axhline(12.0, color="k", lw=0.5, ls="--")
    b.axhline(0.0, color="k", lw=0.5, ls="--")
    b.set_ylabel("pump voltage (V)")
    b.set_xlabel("time (s)")
    b.legend(loc="upper right", fontsize=8)
    b.grid(alpha=0.3)
    return _save(fig, path)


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
