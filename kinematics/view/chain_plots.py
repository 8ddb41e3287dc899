"""PNG plots of whole-chain runs: every joint's angle, the pressures, and the tip path. Drawn
directly (:mod:`drawing.panels`): no plotting library imported."""

from __future__ import annotations

import math
from pathlib import Path

from drawing.panels import DASHED, DOTTED, Panel, colour, panels_canvas, series
from kinematics.sim.chain import ChainRun

DEG = 180.0 / math.pi
PX_PER_IN = 110  # the figures' resolution
MOST_LEGEND_JOINTS = 6  # more joints than this: the pressure legend would cover the plot


def _write(grid: list[list[Panel]], size_in: tuple[float, float], path: Path, title: str) -> Path:
    canvas = panels_canvas(grid, (round(size_in[0] * PX_PER_IN), round(size_in[1] * PX_PER_IN)), title)
    Path(path).write_bytes(canvas.png())
    return Path(path)


def plot_joints(run: ChainRun, path: Path, title: str) -> Path:
    """Desired, actual and estimated angle of every joint against time."""
    n = len(run.joint_names)
    t = run.t_s
    grid = [[Panel([series(t, run.trajectory.q_rad[:, i] * DEG, "#000000", 1.0, DASHED, label="desired"),
                    series(t, run.q_rad[:, i] * DEG, colour(0), 1.2, label="actual"),
                    series(t, run.q_hat_rad[:, i] * DEG, colour(1), 0.6, label="estimate", opacity=0.7)],
                   f"{name} (deg)", "time (s)" if i == n - 1 else "", legend=i == 0)]
            for i, name in enumerate(run.joint_names)]
    return _write(grid, (9.0, 1.8 * n + 1.0), path, title)


def plot_pressures(run: ChainRun, path: Path, title: str) -> Path:
    """Top and bottom pouch pressure and pump voltage of every joint."""
    t = run.t_s
    pressures, volts = [], []
    for i, name in enumerate(run.joint_names):
        pressures += [series(t, run.pressure_psi[:, 0, i], colour(i), 1.0, label=f"{name} top"),
                      series(t, run.pressure_psi[:, 1, i], colour(i), 1.0, DOTTED, label=f"{name} bottom")]
        volts += [series(t, run.voltage_v[:, 0, i], colour(i), 0.6), series(t, run.voltage_v[:, 1, i], colour(i), 0.6, DOTTED)]
    grid = [[Panel(pressures, "pouch pressure (psi)", legend=len(run.joint_names) <= MOST_LEGEND_JOINTS)],
            [Panel(volts, "pump voltage (V)", "time (s)")]]
    return _write(grid, (9.0, 5.0), path, title)


def plot_tip(run: ChainRun, path: Path, title: str) -> Path:
    """The tip's path (actual, and desired for tip tasks) in three orthogonal views, mm."""
    actual = run.tip_m * 1e3
    desired = run.trajectory.tip_m * 1e3 if run.trajectory.tip_m is not None else None
    row = []
    for k, (a, b, label) in enumerate(((0, 1, "top view (x, y)"), (0, 2, "side view (x, z)"), (1, 2, "end view (y, z)"))):
        lines = [series(desired[:, a], desired[:, b], "#000000", 1.0, DASHED, label="desired")] if desired is not None else []
        lines.append(series(actual[:, a], actual[:, b], colour(0), 1.0, label="actual"))
        row.append(Panel(lines, "xyz"[b] + " (mm)", "xyz"[a] + " (mm)", title=label, equal=True, legend=k == 0))
    return _write([row], (12.0, 4.2), path, title)
