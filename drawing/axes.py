"""Plot axes on a :class:`~drawing.canvas.Canvas`: data to pixels, ticks and their labels, axis
labels, a grid, legends and a colour bar. Sizes are pixels of the final picture."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from drawing.canvas import Canvas, Stroke, text_width_px

FRAME = Stroke("#000000", 1.0)
GRID = Stroke("#b0b0b0", 0.6)
TICK_PX = 4.0
LABEL_GAP_PX = 3.0
MINUS = "\u2212"  # tick labels use a typographic minus, as plotting libraries write them


def nice_ticks(lo: float, hi: float, most: int = 8) -> list[float]:
    """Round tick values (steps of 1, 2, 2.5 or 5 times a power of ten) within [lo, hi], at most
    ``most`` of them."""
    span = hi - lo
    if not span > 0 or not math.isfinite(span):
        return [lo]
    magnitude = 10.0 ** math.floor(math.log10(span / most))
    step = next((f * magnitude for f in (1.0, 2.0, 2.5, 5.0) if span / (f * magnitude) <= most), 10.0 * magnitude)
    first = math.ceil(lo / step - 1e-9)
    count = math.floor(hi / step + 1e-9) - first + 1
    return [round((first + i) * step, 12) for i in range(count)]


def tick_label(value: float, ticks: Sequence[float]) -> str:
    """``value`` with as many decimals as the ticks need (the same for all), a typographic minus."""
    step = abs(ticks[1] - ticks[0]) if len(ticks) > 1 else 1.0
    decimals = next((d for d in range(12) if all(abs(round(t, d) - t) <= 1e-9 * step for t in ticks)), 12)
    text = f"{value:.{decimals}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")
    return text.replace("-", MINUS)


def equal_aspect(box: tuple[float, float, float, float], xlim: tuple[float, float],
                 ylim: tuple[float, float]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Limits widened about their middles so one data unit is as long in x as in y in ``box``."""
    left, top, right, bottom = box
    (x0, x1), (y0, y1) = xlim, ylim
    sx, sy = (right - left) / max(x1 - x0, 1e-12), (bottom - top) / max(y1 - y0, 1e-12)
    if sx > sy:  # x would be stretched: widen x
        half, mid = (right - left) / sy / 2.0, (x0 + x1) / 2.0
        return (mid - half, mid + half), ylim
    half, mid = (bottom - top) / sx / 2.0, (y0 + y1) / 2.0
    return xlim, (mid - half, mid + half)


def padded(values: np.ndarray, fraction: float = 0.05) -> tuple[float, float]:
    """(min, max) of ``values`` widened by ``fraction`` of the range each side."""
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = (hi - lo) * fraction or max(abs(lo), 1.0) * fraction
    return lo - pad, hi + pad


@dataclass(frozen=True)
class Axes:
    """A plotting area ``box`` (left, top, right, bottom, px) on ``canvas`` showing ``xlim`` x ``ylim``."""

    canvas: Canvas
    box: tuple[float, float, float, float]
    xlim: tuple[float, float]
    ylim: tuple[float, float]

    def px(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Data coordinates to pixels: N x 2."""
        left, top, right, bottom = self.box
        (x0, x1), (y0, y1) = self.xlim, self.ylim
        px = left + (np.asarray(x, dtype=float) - x0) * (right - left) / (x1 - x0)
        py = bottom - (np.asarray(y, dtype=float) - y0) * (bottom - top) / (y1 - y0)
        return np.column_stack([np.ravel(px), np.ravel(py)])

    def line(self, x: ArrayLike, y: ArrayLike, stroke: Stroke, group: str | None = None) -> None:
        self.canvas.lines([self.px(x, y)], stroke, group)

    def hline(self, y: float, stroke: Stroke) -> None:
        self.line(list(self.xlim), [y, y], stroke)

    def vline(self, x: float, stroke: Stroke) -> None:
        self.line([x, x], list(self.ylim), stroke)

    def frame(self, xlabel: str, ylabel: str, title: str | None = None, grid: bool = False,
              size_px: float = 10.0, title_px: float = 12.0) -> None:
        """The box, ticks with labels (``size_px``), the axis labels, the grid and the title
        (each line of ``title`` centred above the box)."""
        left, top, right, bottom = self.box
        xticks = nice_ticks(min(self.xlim), max(self.xlim))
        yticks = nice_ticks(min(self.ylim), max(self.ylim))
        if grid:
            for x in xticks:
                self.vline(x, GRID)
            for y in yticks:
                self.hline(y, GRID)
        self.canvas.rect(self.box, stroke=FRAME)
        ticks, widest = [], 0.0
        for x in xticks:
            (px, _), = self.px([x], [0.0])
            ticks.append(np.array([[px, bottom], [px, bottom + TICK_PX]]))
            self.canvas.text(px, bottom + TICK_PX + LABEL_GAP_PX + size_px, tick_label(x, xticks), size_px, anchor="middle")
        for y in yticks:
            (_, py), = self.px([0.0], [y])
            ticks.append(np.array([[left - TICK_PX, py], [left, py]]))
            label = tick_label(y, yticks)
            widest = max(widest, text_width_px(label, size_px))
            self.canvas.text(left - TICK_PX - LABEL_GAP_PX, py + 0.35 * size_px, label, size_px, anchor="end")
        self.canvas.lines(ticks, FRAME)
        label_px = size_px * 1.1
        self.canvas.text((left + right) / 2.0, bottom + TICK_PX + 2 * LABEL_GAP_PX + size_px + 1.3 * label_px, xlabel, label_px,
                         anchor="middle")
        self.canvas.text(left - TICK_PX - 2 * LABEL_GAP_PX - widest - 0.6 * label_px, (top + bottom) / 2.0, ylabel, label_px,
                         vertical=True)
        if title:
            lines = title.split("\n")
            for i, line in enumerate(lines):
                baseline = top - 0.5 * title_px - (len(lines) - 1 - i) * 1.25 * title_px
                self.canvas.text((left + right) / 2.0, baseline, line, title_px, anchor="middle")


@dataclass(frozen=True)
class LegendEntry:
    """One legend row: a line sample (``stroke``), or a marker of ``marker_colour``."""

    label: str
    stroke: Stroke | None = None
    marker_colour: str | None = None
    marker: Literal["o", "x"] = "o"


SAMPLE_PX = 22.0


def legend_size(entries: Sequence[LegendEntry], size_px: float, title: str | None = None) -> tuple[float, float]:
    """Width and height of :func:`draw_legend`'s box, px."""
    rows = len(entries) + (1 if title else 0)
    labels = [text_width_px(e.label, size_px) for e in entries] + ([text_width_px(title, size_px * 1.1)] if title else [])
    return SAMPLE_PX + 3 * size_px + max(labels, default=0.0), rows * 1.45 * size_px + 0.8 * size_px


def draw_legend(canvas: Canvas, entries: Sequence[LegendEntry], corner: tuple[float, float], size_px: float,
                title: str | None = None, frame: bool = True) -> None:
    """A legend box with its top left at ``corner``: one row per entry, a title row first."""
    width, height = legend_size(entries, size_px, title)
    x0, y0 = corner
    if frame:
        canvas.rect((x0, y0, x0 + width, y0 + height), fill="#ffffff", stroke=Stroke("#cccccc", 1.0))
    row = 1.45 * size_px
    y = y0 + 0.4 * size_px + row * 0.75
    if title:
        canvas.text(x0 + width / 2.0, y, title, size_px * 1.1, anchor="middle")
        y += row
    for entry in entries:
        sample_x = x0 + size_px
        mid = y - 0.35 * size_px
        if entry.stroke is not None:
            canvas.lines([np.array([[sample_x, mid], [sample_x + SAMPLE_PX, mid]])], entry.stroke)
        elif entry.marker_colour is not None:
            draw_marker(canvas, np.array([[sample_x + SAMPLE_PX / 2.0, mid]]), entry.marker_colour, entry.marker, size_px * 0.4)
        canvas.text(sample_x + SAMPLE_PX + size_px * 0.6, y, entry.label, size_px)
        y += row


def draw_marker(canvas: Canvas, xy: np.ndarray, colour: str, marker: Literal["o", "x"], radius_px: float,
                group: str | None = None) -> None:
    """Markers at ``xy`` (N x 2, px): filled discs, or crosses of two strokes."""
    if marker == "o":
        canvas.dots(xy, [colour] * len(xy), radius_px, group)
        return
    r = radius_px
    strokes = ([np.array([[x - r, y - r], [x + r, y + r]]) for x, y in xy]
               + [np.array([[x - r, y + r], [x + r, y - r]]) for x, y in xy])
    canvas.lines(strokes, Stroke(colour, max(1.5, r / 3.0)), group)


def draw_colour_bar(canvas: Canvas, box: tuple[float, float, float, float], limits: tuple[float, float],
                    colour_of: Callable[[np.ndarray], list[str]], label: str, size_px: float, steps: int = 64) -> None:
    """A vertical colour bar in ``box`` from ``limits[0]`` (bottom) to ``limits[1]`` (top), ticks
    on its right, ``label`` beside them."""
    left, top, right, bottom = box
    colours = colour_of((np.arange(steps) + 0.5) / steps)
    height = (bottom - top) / steps
    for i, colour in enumerate(colours):
        canvas.rect((left, bottom - (i + 1) * height - 0.5, right, bottom - i * height + 0.5), fill=colour)
    canvas.rect(box, stroke=FRAME)
    lo, hi = limits
    ticks = nice_ticks(lo, hi, 6)
    widest = 0.0
    marks = []
    for value in ticks:
        y = bottom - (value - lo) / (hi - lo) * (bottom - top) if hi > lo else (top + bottom) / 2.0
        marks.append(np.array([[right, y], [right + TICK_PX, y]]))
        text = tick_label(value, ticks)
        widest = max(widest, text_width_px(text, size_px))
        canvas.text(right + TICK_PX + LABEL_GAP_PX, y + 0.35 * size_px, text, size_px)
    canvas.lines(marks, FRAME)
    canvas.text(right + TICK_PX + 2 * LABEL_GAP_PX + widest + 0.7 * size_px, (top + bottom) / 2.0, label, size_px * 1.1,
                vertical=True)
