"""The picture of a layout that does not fit: what the layout had built when a stage reported its
shortfalls (:class:`laminate.layout.lanes.shortfalls.LayoutError`), each one marked.

Drawn for ``laminate check --preview FILE.svg`` and, as ``preview.svg`` and ``preview.png``, by
``laminate build --allow-drc-errors``, in the preview's frame and scale
(:func:`export.preview.plan_axes`). SVG groups: ``links`` (each link's rigid outline),
``gaps`` (the bending gaps), ``regions`` (every joint's region: its links within the pouch's
reach of the axis), ``SHORTFALL`` (a translucent mark on each failing joint's region, or where a
channel leaves its edge bond) and ``SHORTFALL_<joint>`` (its label: the joint and what is missing;
and its line under the drawing: the binding links and the first fix's fields and values).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from shapely.geometry.base import BaseGeometry

from drawing.axes import Axes, LegendEntry, draw_legend, legend_size
from drawing.canvas import Canvas, Stroke
from export.preview import DRC_COLOUR, DRC_OPACITY, LEGEND_PX, MARGIN_PX, TICK_PX, TITLE_PX, plan_axes
from laminate.layout.lanes.shortfalls import LayoutError, Shortfall

LINK_STROKE = Stroke("#444444", 1.6)
GAP_STROKE = Stroke("#999999", 1.2)
REGION_STROKE = Stroke("#1f77b4", 1.0, (5.0, 3.0))
SHORTFALL_LAYER = "SHORTFALL"
LABEL_OFFSET_PX = 6.0
LINE_SPACING = 1.6
"""rows of the lines under the drawing, in text heights"""


def _rings(axes: Axes, shape: BaseGeometry) -> list[np.ndarray]:
    """Each polygon's exterior of ``shape`` in px, closed."""
    return [axes.px(*np.asarray(p.exterior.coords)[:, :2].T) for p in getattr(shape, "geoms", [shape]) if not p.is_empty]


def _fix_line(shortfall: Shortfall) -> str:
    """The line under the drawing: what is missing and the first fix."""
    where = "along the axis" if shortfall.direction == "along" else "to the edge"
    text = f"{shortfall.joint}: {shortfall.missing_mm:.2f} mm missing {where} (links {', '.join(shortfall.links)})"
    if shortfall.fixes:
        text += ": " + shortfall.fixes[0].text()
    return text


def failure_canvas(error: LayoutError) -> Canvas:
    """The links, gaps and joint regions the layout had built, every shortfall marked and
    labelled, and under the drawing a line per shortfall with its first fix."""
    regions = error.regions
    linkage = regions.linkage
    entries = [
        LegendEntry("links", LINK_STROKE), LegendEntry("gaps", GAP_STROKE), LegendEntry("joint regions", REGION_STROKE),
        LegendEntry(f"{SHORTFALL_LAYER}: {len(error.shortfalls)} too small", marker_colour=DRC_COLOUR),
    ]
    bounds = np.array([linkage.outline.bounds] + [s.marker.bounds for s in error.shortfalls])
    row = LINE_SPACING * LEGEND_PX
    axes = plan_axes((bounds[:, 0].min(), bounds[:, 1].min(), bounds[:, 2].max(), bounds[:, 3].max()),
                     legend_size(entries, LEGEND_PX, "layout"), below_px=row * len(error.shortfalls))
    canvas = axes.canvas
    canvas.lines([r for link in linkage.links for r in _rings(axes, link.polygon)], LINK_STROKE, "links")
    canvas.lines([r for joint in linkage.joints for r in _rings(axes, joint.gap)], GAP_STROKE, "gaps")
    canvas.lines([r for region in regions.regions.values() for r in _rings(axes, region.region)], REGION_STROKE, "regions")
    marks = [r[:-1] for s in error.shortfalls for r in _rings(axes, s.marker)]
    canvas.polygons(marks, DRC_COLOUR, DRC_OPACITY, Stroke(DRC_COLOUR, 1.6, opacity=DRC_OPACITY), group=SHORTFALL_LAYER)
    below = axes.box[3] + MARGIN_PX["bottom"]
    for index, shortfall in enumerate(error.shortfalls):
        group = f"{SHORTFALL_LAYER}_{shortfall.joint}"
        minx, _, _, maxy = shortfall.marker.bounds
        (x, y), = axes.px([minx], [maxy])
        canvas.text(x, y - LABEL_OFFSET_PX, f"{shortfall.joint}: {shortfall.missing_mm:.2f} mm", LEGEND_PX, DRC_COLOUR,
                    group=group)
        canvas.text(axes.box[0], below + (index + 0.5) * row, _fix_line(shortfall), LEGEND_PX, group=group)
    axes.frame("x (mm)", "y (mm)", f"{regions.design.name}: the layout does not fit ({len(error.shortfalls)} shortfall(s))",
               size_px=TICK_PX, title_px=TITLE_PX)
    draw_legend(canvas, entries, (axes.box[2] + MARGIN_PX["gap"], axes.box[1]), LEGEND_PX, "layout")
    return canvas


def write_failure_previews(error: LayoutError, out: Path) -> None:
    """``OUT/preview.svg`` and ``OUT/preview.png`` of a layout that does not fit."""
    canvas = failure_canvas(error)
    (out / "preview.svg").write_text(canvas.svg(), encoding="utf-8")
    (out / "preview.png").write_bytes(canvas.png())
