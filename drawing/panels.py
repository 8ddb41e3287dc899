"""Line plots in a grid of panels (time series, paths): the simulation's and the bench's plots.

A figure is rows of :class:`Panel`, each a list of :class:`Series` (x, y, how the line is drawn,
its legend label), laid out on one :class:`~drawing.canvas.Canvas` of a fixed size: the same data
give the same bytes. Panels of a column share their x range (time); a panel's y range is its
data's, padded, unless it gives one. Lines longer than the panel is wide are thinned to a
min-max envelope per pixel column, which draws the same picture from a few thousand points.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from drawing.axes import Axes, LegendEntry, draw_legend, equal_aspect, legend_size, padded
from drawing.canvas import Canvas, Stroke

CYCLE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
"""The ten line colours plotting libraries cycle through (Tableau 10), first to last."""
DASHED = (6.0, 3.0)
DOTTED = (1.5, 2.5)
MARGIN_PX = {"left": 78.0, "right": 16.0, "top": 30.0, "bottom": 50.0}
"""Around each panel: room for its tick labels, axis labels and title, px."""
SUPTITLE_PX = 34.0
TICK_PX, LEGEND_PX, TITLE_PX = 10.0, 9.0, 12.0


def colour(i: int) -> str:
    """The ``i``-th colour of :data:`CYCLE` (wrapping round)."""
    return CYCLE[i % len(CYCLE)]


@dataclass(frozen=True)
class Series:
    """One line: ``x`` and ``y`` of equal length (NaNs break it), drawn with ``stroke``."""

    x: np.ndarray
    y: np.ndarray
    stroke: Stroke
    label: str | None = None


def series(x: ArrayLike, y: ArrayLike, colour_: str, width_px: float = 1.2, dash_px: tuple[float, ...] = (),
           label: str | None = None, opacity: float = 1.0) -> Series:
    return Series(np.asarray(x, dtype=float), np.asarray(y, dtype=float), Stroke(colour_, width_px, dash_px, opacity), label)


@dataclass(frozen=True)
class Panel:
    """One plotting area: its lines, axis labels, an optional title, fixed y limits and
    horizontal reference lines; ``equal``: one unit as long in x as in y (a path seen from one side)."""

    lines: Sequence[Series]
    ylabel: str
    xlabel: str = ""
    title: str | None = None
    ylim: tuple[float, float] | None = None
    hlines: Sequence[tuple[float, Stroke]] = field(default_factory=tuple)
    equal: bool = False
    legend: bool = True


def _range(values: np.ndarray, fraction: float) -> tuple[float, float]:
    """(min, max) of ``values`` widened by ``fraction`` each side, never empty (a constant gets a unit span)."""
    lo, hi = padded(values, fraction)
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


def _finite(values: Sequence[np.ndarray]) -> np.ndarray:
    data = np.concatenate([np.ravel(v) for v in values]) if values else np.zeros(0)
    data = data[np.isfinite(data)]
    return data if data.size else np.array([0.0, 1.0])


def thinned(x: np.ndarray, y: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced to the first, lowest, highest and last point of each of ``columns`` equal
    stretches of the samples (in their order), when there are more than four per stretch: the
    line looks the same at that many pixels across."""
    n = x.size
    if n <= 4 * columns or columns < 1:
        return x, y
    per = -(-n // columns)
    chunks = np.concatenate([y, np.full(per * columns - n, np.nan)]).reshape(columns, per)
    finite = np.isfinite(chunks)
    starts = np.arange(columns) * per
    lowest = starts + np.where(finite, chunks, np.inf).argmin(axis=1)
    highest = starts + np.where(finite, chunks, -np.inf).argmax(axis=1)
    index = np.unique(np.concatenate([starts, lowest, highest, np.minimum(starts + per - 1, n - 1)]))
    index = index[index < n]
    return x[index], y[index]


def _draw_line(axes: Axes, line: Series, columns: int) -> None:
    x, y = thinned(line.x, line.y, columns)
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return
    # each finite run is its own polyline: a NaN breaks the line, as plotting libraries draw it
    breaks = np.flatnonzero(np.diff(ok.astype(int)) != 0) + 1
    pieces = [axes.px(xs[m], ys[m]) for xs, ys, m in zip(np.split(x, breaks), np.split(y, breaks), np.split(ok, breaks),
                                                           strict=True) if m.all() and m.size > 1]
    axes.canvas.lines(pieces, line.stroke)


def _panel(canvas: Canvas, box: tuple[float, float, float, float], panel: Panel, xlim: tuple[float, float]) -> None:
    ylim = panel.ylim or _range(_finite([s.y for s in panel.lines] + [np.array([y for y, _ in panel.hlines])]), 0.05)
    if panel.equal:
        xs = _range(_finite([s.x for s in panel.lines]), 0.05)
        xlim, ylim = equal_aspect(box, xs, ylim)
    axes = Axes(canvas, box, xlim, ylim)
    axes.frame(panel.xlabel, panel.ylabel, panel.title, grid=True, size_px=TICK_PX, title_px=TITLE_PX)
    for y, stroke in panel.hlines:
        axes.hline(y, stroke)
    columns = int(box[2] - box[0])
    for line in panel.lines:
        _draw_line(axes, line, columns)
    entries = [LegendEntry(s.label, s.stroke) for s in panel.lines if s.label]
    if panel.legend and entries:
        width, _ = legend_size(entries, LEGEND_PX)
        draw_legend(canvas, entries, (box[2] - width - 6.0, box[1] + 6.0), LEGEND_PX)


def panels_canvas(grid: Sequence[Sequence[Panel]], size_px: tuple[int, int], title: str | None = None) -> Canvas:
    """The figure: ``grid`` rows of panels (every row as many), ``size_px`` (width, height) in all,
    ``title`` above them. Panels of a column share the x range of their lines (unless equal-aspect)."""
    width, height = size_px
    rows, cols = len(grid), max(len(r) for r in grid)
    canvas = Canvas(width, height)
    top0 = SUPTITLE_PX if title else 0.0
    cell_w, cell_h = width / cols, (height - top0) / rows
    for c in range(cols):
        column = [row[c] for row in grid if c < len(row)]
        xlim = _range(_finite([s.x for p in column for s in p.lines]), 0.0)
        for r, row in enumerate(grid):
            if c >= len(row):
                continue
            left, top = c * cell_w + MARGIN_PX["left"], top0 + r * cell_h + MARGIN_PX["top"]
            box = (left, top, (c + 1) * cell_w - MARGIN_PX["right"], top0 + (r + 1) * cell_h - MARGIN_PX["bottom"])
            _panel(canvas, box, row[c], xlim)
    if title:
        canvas.text(width / 2.0, 22.0, title, 14.0, anchor="middle")
    return canvas
