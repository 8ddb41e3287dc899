"""Colour maps for plots."""

from __future__ import annotations

import numpy as np

VIRIDIS_STOPS = (
    "#440154", "#48186a", "#472d7b", "#424086", "#3b528b", "#33638d", "#2c728e", "#26828e", "#21918c",
    "#1fa088", "#28ae80", "#3fbc73", "#5ec962", "#84d44b", "#addc30", "#d8e219", "#fde725",
)
"""viridis (van der Walt and Smith, CC0) at 17 evenly spaced values, as matplotlib tabulates it;
between the stops it is interpolated linearly, which the eye cannot tell from the full table."""


def _stops_rgb() -> np.ndarray:
    return np.array([[int(c[i : i + 2], 16) for i in (1, 3, 5)] for c in VIRIDIS_STOPS], dtype=float)


def viridis(values: np.ndarray) -> list[str]:
    """``#rrggbb`` of each value in [0, 1] (clipped) on the viridis map."""
    stops = _stops_rgb()
    where = np.clip(np.asarray(values, dtype=float), 0.0, 1.0) * (len(stops) - 1)
    grid = np.arange(len(stops))
    rgb = np.rint(np.column_stack([np.interp(where, grid, stops[:, k]) for k in range(3)])).astype(int)
    return ["#{:02x}{:02x}{:02x}".format(*c) for c in rgb.tolist()]


def shade(colour: str, towards_black: float) -> str:
    """``#rrggbb`` mixed ``towards_black`` (0-1) of the way to black."""
    rgb = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
    return "#" + "".join(f"{round(c * (1.0 - towards_black)):02x}" for c in rgb)
