"""PNG plots of whole-chain runs: every joint's angle, the pressures, and the tip path."""

from __future__ import annotations

import math
from pathlib import Path

from kinematics.sim.chain import ChainRun
from kinematics.view.figures import new_figure, save_figure

DEG = 180.0 / math.pi


def plot_joints(run: ChainRun, path: Path, title: str) -> Path:
    """Desired, actual and estimated angle of every joint against time."""
    n = len(run.joint_names)
    fig = new_figure(9.0, 1.8 * n + 1.0)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for i, (ax, name) in enumerate(zip(axes, run.joint_names, strict=True)):
        ax.plot(run.t_s, run.trajectory.q_rad[:, i] * DEG, "k--", lw=1.0, label="desired")
        ax.plot(run.t_s, run.q_rad[:, i] * DEG, "C0", lw=1.2, label="actual")
        ax.plot(run.t_s, run.q_hat_rad[:, i] * DEG, "C1", lw=0.6, alpha=0.7, label="estimate")
        ax.set_ylabel(f"{name} (deg)")
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path


def plot_pressures(run: ChainRun, path: Path, title: str) -> Path:
    """Top and bottom pouch pressure and pump voltage of every joint."""
    fig = new_figure(9.0, 5.0)
    ax_p, ax_v = fig.subplots(2, 1, sharex=True)
    for i, name in enumerate(run.joint_names):
        ax_p.plot(run.t_s, run.pressure_psi[:, 0, i], f"C{i % 10}", lw=1.0, label=f"{name} top")
        ax_p.plot(run.t_s, run.pressure_psi[:, 1, i], f"C{i % 10}", ls=":", lw=1.0, label=f"{name} bottom")
        ax_v.plot(run.t_s, run.voltage_v[:, 0, i], f"C{i % 10}", lw=0.6)
        ax_v.plot(run.t_s, run.voltage_v[:, 1, i], f"C{i % 10}", ls=":", lw=0.6)
    ax_p.set_ylabel("pouch pressure (psi)")
    ax_v.set_ylabel("pump voltage (V)")
    ax_v.set_xlabel("time (s)")
    ax_p.set_title(title)
    if len(run.joint_names) <= 6:
        ax_p.legend(fontsize=6, ncol=2, loc="upper right")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path


def plot_tip(run: ChainRun, path: Path, title: str) -> Path:
    """The tip's path (actual, and desired for tip tasks) in three orthogonal views, mm."""
    fig = new_figure(12.0, 4.2)
    axes = fig.subplots(1, 3)
    actual = run.tip_m * 1e3
    desired = run.trajectory.tip_m * 1e3 if run.trajectory.tip_m is not None else None
    for ax, (a, b, label) in zip(axes, ((0, 1, "top view (x, y)"), (0, 2, "side view (x, z)"), (1, 2, "end view (y, z)")),
                                 strict=True):
        if desired is not None:
            ax.plot(desired[:, a], desired[:, b], "k--", lw=1.0, label="desired")
        ax.plot(actual[:, a], actual[:, b], "C0", lw=1.0, label="actual")
        ax.set_xlabel("xyz"[a] + " (mm)")
        ax.set_ylabel("xyz"[b] + " (mm)")
        ax.set_title(label, fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path
