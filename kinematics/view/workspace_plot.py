"""``OUT/workspace.png``: where the end effector can reach, in three views.

The tip positions at seeded configurations drawn uniformly within the joint limits
(:func:`kinematics.robot.kinematics.sample_workspace`), in the fabrication frame (mm): seen from
above (x-y, with the flat laminate's outline), from the front (x-z) and from the side (y-z),
coloured by tip height. The tip at rest is marked. Drawn directly (:mod:`drawing`); same design,
same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from drawing.axes import Axes, LegendEntry, draw_colour_bar, draw_legend, draw_marker, equal_aspect, padded
from drawing.canvas import Canvas, Stroke
from drawing.colours import viridis
from kinematics.robot.chain import Chain, build_chain
from kinematics.robot.kinematics import sample_workspace, tip_position
from laminate.design.provenance import stamp_line
from laminate.layout.layers.paths import Laminate

WORKSPACE_PNG = "workspace.png"
# Enough points that the reachable region reads as a solid cloud for 1-3 joints and still
# shows the envelope of long chains, at well under a second of forward kinematics.
WORKSPACE_SAMPLES = 4000
WORKSPACE_SEED = 0
MM_PER_M = 1e3

_VIEWS = (
    ("from above (x-y)", 0, 1, "x (mm)", "y (mm)"),
    ("from the front (x-z)", 0, 2, "x (mm)", "z (mm)"),
    ("from the side (y-z)", 1, 2, "y (mm)", "z (mm)"),
)
SIZE_PX = (1800, 640)
VIEW_LEFT_PX, VIEW_GAP_PX, VIEW_TOP_PX, VIEW_BOTTOM_PX = 70.0, 80.0, 64.0, 66.0
COLOUR_BAR_PX = (130.0, 18.0)
"""Room on the right for the colour bar and its labels, and the bar's width, px."""
DOT_RADIUS_PX = 1.6
TICK_PX, TITLE_PX, SUPTITLE_PX, NOTE_PX = 11.0, 14.0, 13.0, 9.5
OUTLINE = Stroke("#4d4d4d", 1.2)
FLAT = Stroke("#4d4d4d", 2.2)
REST_COLOUR = "#dc143c"


def _limits(values: list[ArrayLike]) -> tuple[float, float]:
    return padded(np.concatenate([np.ravel(v) for v in values]))


def workspace_canvas(laminate: Laminate, chain: Chain | None = None) -> Canvas:
    """The three-view drawing of the reachable tip positions."""
    chain = chain or build_chain(laminate)
    _, points = sample_workspace(chain, WORKSPACE_SAMPLES, WORKSPACE_SEED)
    points = points * MM_PER_M
    rest = tip_position(chain, chain.neutral()) * MM_PER_M
    outline = np.asarray(laminate.linkage.outline.exterior.coords)[:, :2]
    z_range = (float(points[:, 2].min()), float(points[:, 2].max()))
    span = z_range[1] - z_range[0]
    colours = viridis((points[:, 2] - z_range[0]) / span if span > 0 else np.full(len(points), 0.5))
    width, height = SIZE_PX
    canvas = Canvas(width, height, supersample=1)  # a cloud of dots on a grid: nothing to smooth
    view_w = (width - VIEW_LEFT_PX - 2 * VIEW_GAP_PX - COLOUR_BAR_PX[0]) / 3.0
    for k, (title, i, j, xlabel, ylabel) in enumerate(_VIEWS):
        left = VIEW_LEFT_PX + k * (view_w + VIEW_GAP_PX)
        box = (left, VIEW_TOP_PX, left + view_w, height - VIEW_BOTTOM_PX)
        flat = outline if (i, j) == (0, 1) else np.array([[outline[:, i].min(), 0.0], [outline[:, i].max(), 0.0]])
        xlim = _limits([points[:, i], flat[:, 0], [rest[i]]])
        ylim = _limits([points[:, j], flat[:, 1], [rest[j]]])
        axes = Axes(canvas, box, *equal_aspect(box, xlim, ylim))
        axes.frame(xlabel, ylabel, title, grid=True, size_px=TICK_PX, title_px=TITLE_PX)
        canvas.dots(axes.px(points[:, i], points[:, j]), colours, DOT_RADIUS_PX)
        axes.line(flat[:, 0], flat[:, 1], OUTLINE if (i, j) == (0, 1) else FLAT)
        draw_marker(canvas, axes.px([rest[i]], [rest[j]]), REST_COLOUR, "x", 6.0)
        if k == 0:
            entries = [LegendEntry("flat laminate", OUTLINE), LegendEntry("tip at rest", marker_colour=REST_COLOUR, marker="x")]
            draw_legend(canvas, entries, (box[0] + 8.0, box[1] + 8.0), TICK_PX)
    bar_left = width - COLOUR_BAR_PX[0] + 10.0
    draw_colour_bar(canvas, (bar_left, VIEW_TOP_PX + 30.0, bar_left + COLOUR_BAR_PX[1], height - VIEW_BOTTOM_PX - 30.0),
                    z_range, viridis, "tip height z (mm)", TICK_PX)
    limits = ", ".join(
        f"{j.name} {np.degrees(j.lower_rad):.0f}..{np.degrees(j.upper_rad):.0f} deg" for j in chain.joints[:6]
    ) + (" ..." if len(chain.joints) > 6 else "")
    canvas.text(width / 2.0, 20.0, f"{laminate.design.name}: reachable end-effector positions, {WORKSPACE_SAMPLES} "
                f"configurations within the joint limits ({limits})", SUPTITLE_PX, anchor="middle")
    canvas.text(width - 8.0, height - 8.0, stamp_line(laminate.design), NOTE_PX, "#666666", anchor="end")
    return canvas


def write_workspace_png(laminate: Laminate, folder: Path, chain: Chain | None = None) -> None:
    """Build step: ``OUT/workspace.png`` (of ``chain`` when given)."""
    (Path(folder) / WORKSPACE_PNG).write_bytes(workspace_canvas(laminate, chain).png())
