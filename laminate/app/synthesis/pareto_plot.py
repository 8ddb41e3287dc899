"""``pareto.png``: every scored design in the plane of the first two objectives (one objective:
against the trial number), feasible designs filled, the non-dominated ones ringed, drawn with
:mod:`drawing` (no figure library)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drawing.axes import Axes, LegendEntry, draw_legend, draw_marker, padded
from drawing.canvas import Canvas, Stroke

SIZE_PX = (720, 520)
BOX_PX = (80.0, 40.0, 700.0, 460.0)
FEASIBLE, INFEASIBLE, PARETO = "#1f77b4", "#bbbbbb", "#d62728"


def pareto_canvas(points: np.ndarray, feasible: np.ndarray, pareto: np.ndarray, labels: Sequence[str],
                  title: str) -> Canvas:
    """``points``: N x 2 (x, y) of every design; ``feasible`` and ``pareto`` masks of N."""
    canvas = Canvas(*SIZE_PX)
    shown = points[feasible] if feasible.any() else points
    axes = Axes(canvas, BOX_PX, padded(shown[:, 0]), padded(shown[:, 1]))
    axes.frame(labels[0], labels[1], title, grid=True)
    inside = ((points[:, 0] >= axes.xlim[0]) & (points[:, 0] <= axes.xlim[1])
              & (points[:, 1] >= axes.ylim[0]) & (points[:, 1] <= axes.ylim[1]))
    for mask, colour, marker in ((~feasible & inside, INFEASIBLE, "x"), (feasible & inside, FEASIBLE, "o")):
        if mask.any():
            draw_marker(canvas, axes.px(points[mask, 0], points[mask, 1]), colour, marker, 4.0)  # type: ignore[arg-type]
    if pareto.any():
        canvas.circles(axes.px(points[pareto, 0], points[pareto, 1]), np.full(int(pareto.sum()), 7.0), Stroke(PARETO, 1.5))
    entries = [LegendEntry("feasible", marker_colour=FEASIBLE), LegendEntry("non-dominated", stroke=Stroke(PARETO, 1.5)),
               LegendEntry("failed a stage (in range)", marker_colour=INFEASIBLE, marker="x")]
    draw_legend(canvas, entries, (BOX_PX[0] + 8.0, BOX_PX[1] + 8.0), 10.0)
    return canvas
