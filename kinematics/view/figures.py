"""Deterministic matplotlib output for the simulation's plots: the same figure always gives the same
bytes. (The build's pictures are drawn directly, with :mod:`drawing`.)"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

# No dates, no software string, a fixed hash salt for SVG element ids.
_METADATA = {
    ".png": {"Software": None},
    ".svg": {"Date": None, "Creator": None},
}


def save_figure(figure: Figure, *paths: Path, dpi: int = 150) -> None:
    """Save ``figure`` to each of ``paths`` (PNG or SVG) reproducibly, then close it."""
    with plt.rc_context({"svg.hashsalt": "laminate", "svg.fonttype": "none", "path.simplify": False}):
        for path in paths:
            figure.savefig(path, dpi=dpi, metadata=_METADATA[Path(path).suffix])
    plt.close(figure)


def new_figure(width_in: float, height_in: float) -> Figure:
    return plt.figure(figsize=(width_in, height_in))
