"""A design that fails to load or lay out: the banner's problems and, where the design loaded
and its links could be split (the flat linkage), a drawing of them with the failing parts marked.

A layout failure has no laminate to preview; what it has is the flat linkage the later stages
could not fit, so that is drawn (:mod:`drawing`): every link outlined, the links and joints a
problem names filled in the marker colour, each joint's axis.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from drawing.axes import Axes, equal_aspect
from drawing.canvas import Canvas, Stroke
from laminate.design.errors import DesignError, Problem
from laminate.design.spec import load_design
from laminate.layout.linkage.links import FlatLinkage, build_linkage

WIDTH_PX, HEIGHT_PX = 900, 420
MARGIN_PX = {"left": 64.0, "top": 40.0, "right": 16.0, "bottom": 48.0}
LINK_STROKE = Stroke("#555555", 1.4)
AXIS_STROKE = Stroke("#1f77b4", 1.0, (4.0, 3.0))
FAIL_COLOUR = "#ff00ff"  # the preview's DRC colour (export.preview.DRC_COLOUR)
FAIL_OPACITY = 0.45
FRAME_MARGIN_MM = 3.0


def problem_entry(problem: Problem, file: str) -> dict[str, Any]:
    """One banner line: where (file, line, field), what, and the fix where the problem carries one."""
    return {"file": file, "line": problem.line, "field": problem.field, "message": problem.message,
            "fix": getattr(problem, "fix", None), "text": problem.render(file)}


def _named(text: str, names: list[str]) -> set[str]:
    return {name for name in names if re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", text)}


def failing_drawing(linkage: FlatLinkage, problems: list[Problem]) -> str:
    """SVG of the flat linkage with every link or joint a problem names (in its message or
    field) filled in :data:`FAIL_COLOUR` (group ``failing``)."""
    text = " ".join(f"{p.field} {p.message}" for p in problems)
    bad = _named(text, [link.name for link in linkage.links] + [joint.name for joint in linkage.joints])
    minx, miny, maxx, maxy = linkage.outline.bounds
    canvas = Canvas(WIDTH_PX, HEIGHT_PX)
    m_px = MARGIN_PX
    box = (m_px["left"], m_px["top"], WIDTH_PX - m_px["right"], HEIGHT_PX - m_px["bottom"])
    m = FRAME_MARGIN_MM
    axes = Axes(canvas, box, *equal_aspect(box, (minx - m, maxx + m), (miny - m, maxy + m)))

    def ring(polygon: Any) -> np.ndarray:
        return axes.px(*np.asarray(polygon.exterior.coords)[:-1, :2].T)

    canvas.lines([np.vstack([ring(link.polygon), ring(link.polygon)[:1]]) for link in linkage.links], LINK_STROKE, "links")
    failing = [ring(link.polygon) for link in linkage.links if link.name in bad]
    failing += [ring(joint.gap) for joint in linkage.joints if joint.name in bad]
    canvas.polygons(failing, FAIL_COLOUR, FAIL_OPACITY, Stroke(FAIL_COLOUR, 1.6), group="failing")
    axes_lines = [axes.px(*np.asarray(joint.chord.coords)[:, :2].T) for joint in linkage.joints]
    canvas.lines(axes_lines, AXIS_STROKE, "axes")
    for joint in linkage.joints:
        (x, y), = axes.px([joint.origin[0]], [joint.origin[1]])
        canvas.text(x + 4.0, y - 4.0, joint.name, 11.0, FAIL_COLOUR if joint.name in bad else "#1f77b4", group="labels")
    axes.frame("x (mm)", "y (mm)", "the flat linkage that failed to lay out (failing parts filled)", size_px=11.0, title_px=13.0)
    return canvas.svg()


def failure_state(design_file: Path, err: DesignError) -> dict[str, Any]:
    """The banner: every problem of ``err``, the stage that failed (``load`` or ``layout``) and
    the failing geometry's SVG where there is some (``None`` otherwise)."""
    problems = [problem_entry(p, err.file) for p in err.problems]
    try:
        design = load_design(design_file)
    except DesignError:
        return {"stage": "load", "problems": problems, "svg": None}
    try:
        svg: str | None = failing_drawing(build_linkage(design), err.problems)
    except DesignError:
        svg = None
    return {"stage": "layout", "problems": problems, "svg": svg}
