"""``trajectory.csv``: the time series of a ``laminate simulate`` run as data.

One row every :data:`ROW_PERIOD_S` of simulated time by default (every 10th control period at
1 kHz; ``simulate --trajectory-every N``: every Nth, down to every 1 ms period; the first row is
t = 0), columns ``t_s`` then per joint ``<joint>_q_rad``, ``<joint>_q_des_rad``,
``<joint>_q_est_rad``, ``<joint>_p_top_psi``, ``<joint>_p_bottom_psi``, ``<joint>_v_top_v``,
``<joint>_v_bottom_v``, and for tip tasks ``tip_x_mm`` ... ``tip_z_des_mm`` (empty before the
task's lead-in ends, where there is no desired tip). Numbers as ``%.9g``, so the same run writes
the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

TRAJECTORY_CSV = "trajectory.csv"
ROW_PERIOD_S = 0.01


def joint_columns(name: str, q: np.ndarray, q_des: np.ndarray, q_est: np.ndarray, pressure_psi: np.ndarray,
                  voltage_v: np.ndarray) -> dict[str, np.ndarray]:
    """The columns of one joint (``pressure_psi``, ``voltage_v``: T x 2, top then bottom)."""
    return {f"{name}_q_rad": q, f"{name}_q_des_rad": q_des, f"{name}_q_est_rad": q_est,
            f"{name}_p_top_psi": pressure_psi[:, 0], f"{name}_p_bottom_psi": pressure_psi[:, 1],
            f"{name}_v_top_v": voltage_v[:, 0], f"{name}_v_bottom_v": voltage_v[:, 1]}


def tip_columns(tip_m: np.ndarray, tip_des_m: np.ndarray) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for axis, i in (("x", 0), ("y", 1), ("z", 2)):
        out[f"tip_{axis}_mm"] = tip_m[:, i] * 1e3
    for axis, i in (("x", 0), ("y", 1), ("z", 2)):
        out[f"tip_{axis}_des_mm"] = tip_des_m[:, i] * 1e3
    return out


def write_trajectory_csv(path: Path, t_s: np.ndarray, columns: dict[str, np.ndarray],
                         row_period_s: float = ROW_PERIOD_S) -> Path:
    """Write ``columns`` (each sampled at ``t_s``) decimated to one row every ``row_period_s``."""
    dt = float(t_s[1] - t_s[0]) if t_s.size > 1 else row_period_s
    stride = max(1, round(row_period_s / dt))
    rows = np.column_stack([t_s[::stride], *(np.asarray(c, dtype=float)[::stride] for c in columns.values())])
    lines = [",".join(["t_s", *columns])]
    lines += [",".join("" if np.isnan(x) else f"{x:.9g}" for x in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
