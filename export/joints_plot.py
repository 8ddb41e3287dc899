"""``OUT/joints.png``: torque against joint angle at several pressures, one panel per distinct joint
design (joints whose pouch geometry, model and rated pressure are the same share a panel titled
with all their names: a 100-joint chain of one joint design gets one panel, not a hundred).

Each pouch works on its own side (top pouch: positive angles and torques; bottom pouch: negative),
from the flat joint to its binding angle limit, by the pouch model of :mod:`laminate.joint_physics`.
The dashed line is the work-equivalent linear spring (the geometric c of the lumped model) at the
rated pressure, whatever the design has identified. Where the build knows the pressure the pumps
sustain (their DC gain at 12 V, what the robot gets), it is drawn in black over the rated fractions.
Drawn directly (:mod:`drawing`), byte-identical across runs: fixed size, no metadata.
"""

from __future__ import annotations

import dataclasses
import math
import re
import textwrap
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from drawing.axes import Axes, LegendEntry, draw_legend, legend_size, padded
from drawing.canvas import Canvas, Stroke
from drawing.colours import viridis
from laminate.design.spec import Design
from laminate.joint_physics import (
    FLAT_CLAMP_CONTRACTION,
    NMM_PER_NM,
    PA_PER_KPA,
    JointAnalysis,
    JointGeometry,
    SideAnalysis,
    analyse_joint,
    joint_torque_curve,
    stiffness_coefficient_m3,
)

JOINTS_PNG = "joints.png"

if TYPE_CHECKING:
    from laminate.layout.layers.paths import Laminate

PRESSURE_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
"""Pressures drawn, as fractions of the joint's rated pressure."""
PANEL_SIZE_PX = (768, 384)
"""One panel with a one-line title, px."""
PANEL_MARGIN_PX = {"left": 72.0, "right": 14.0, "top": 30.0, "bottom": 48.0}
SAMPLES_PER_SIDE = 160
TITLE_WIDTH_CHARS = 80
"""A panel title wraps at this many characters (about the panel's width)."""
TITLE_LINE_PX = 19
"""Extra panel height per wrapped title line, px."""
FOOTER_LINE_PX = 13
"""Height of each line of small print under the panels, px."""
TICK_PX, LEGEND_PX, TITLE_PX, NOTE_PX = 10.0, 10.0, 13.0, 9.0
CURVE_WIDTH_PX = 2.2
LIMIT_STROKE = Stroke("#666666", 1.2, (1.5, 2.5))
SUSTAINED_STROKE = Stroke("#000000", 2.6)
ZERO_STROKE = Stroke("#999999", 1.0)
_NUMBERED = re.compile(r"^(.*?)(\d+)$")


def pressure_colours() -> list[str]:
    """One viridis colour per drawn pressure, dark (low) to light (rated)."""
    n = len(PRESSURE_FRACTIONS)
    return viridis(np.array([0.15 + 0.7 * i / max(1, n - 1) for i in range(n)]))


def joint_names_text(names: list[str]) -> str:
    """``names`` joined by commas, runs of three or more consecutively numbered names with one
    prefix (``j1, j2, j3``) written as a range (``j1–j3``)."""
    numbered = [_NUMBERED.match(name) for name in names]
    parts: list[str] = []
    i = 0
    while i < len(names):
        j = i
        if (head := numbered[i]) is not None:
            prefix, first = head.group(1), int(head.group(2))
            while j + 1 < len(names) and (after := numbered[j + 1]) is not None and after.group(1) == prefix \
                    and int(after.group(2)) == first + j + 1 - i:
                j += 1
        parts.append(f"{names[i]}–{names[j]}" if j - i >= 2 else names[i])
        i = j + 1 if j - i >= 2 else i + 1
    return ", ".join(parts)


def joint_groups(design: Design, sustained_kpa: Mapping[str, float] | None = None) -> list[tuple[list[str], JointAnalysis]]:
    """The design's joints grouped by what their panel draws (the pouch geometry, model and rated
    pressure, i.e. the :class:`JointGeometry` without its name, and the pumps' pressure), in order
    of first appearance: (names, the analysis of the first)."""
    groups: dict[tuple[JointGeometry, float | None], tuple[list[str], JointAnalysis]] = {}
    for joint in design.joints:
        analysis = analyse_joint(design, joint)
        key = (dataclasses.replace(analysis.geometry, name=""), (sustained_kpa or {}).get(joint.name))
        groups.setdefault(key, ([], analysis))[0].append(joint.name)
    return list(groups.values())


def _side_curves(side: SideAnalysis, rated_pa: float, sign: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(degrees, N mm) of each drawn pressure's torque curve on one side, then the linear spring."""
    limit = side.limits.limit_rad
    phis = [limit * i / (SAMPLES_PER_SIDE - 1) for i in range(SAMPLES_PER_SIDE)]
    unit = np.array(joint_torque_curve(side.pouch, 1.0, phis))  # torque per pascal; linear in pressure
    degs = sign * np.degrees(phis)
    curves = [(degs, sign * unit * fraction * rated_pa * NMM_PER_NM) for fraction in PRESSURE_FRACTIONS]
    c = stiffness_coefficient_m3(side.pouch, limit)  # N m/(rad Pa)
    curves.append((np.array([0.0, sign * math.degrees(limit)]), np.array([sign * c * rated_pa * limit * NMM_PER_NM, 0.0])))
    return curves


def _panel(canvas: Canvas, top_px: float, height_px: float, analysis: JointAnalysis, title: str,
           sustained_kpa: float | None = None) -> None:
    """One joint design's panel: both pouches' torque curves, their limits and the legend."""
    rated = analysis.geometry.rated_pressure_pa
    sides = [(analysis.top, +1.0), (analysis.bottom, -1.0)]
    curves = [_side_curves(side, rated, sign) for side, sign in sides]
    xs = np.concatenate([x for side in curves for x, _ in side])
    ys = np.concatenate([y for side in curves for _, y in side])
    m = PANEL_MARGIN_PX
    box = (m["left"], top_px + m["top"] + TITLE_LINE_PX * title.count("\n"), PANEL_SIZE_PX[0] - m["right"],
           top_px + height_px - m["bottom"])
    axes = Axes(canvas, box, padded(xs), padded(ys))
    axes.frame("joint angle (deg; + toward the top face)", "pouch torque (N mm)", title, grid=True,
               size_px=TICK_PX, title_px=TITLE_PX)
    axes.hline(0.0, ZERO_STROKE)
    axes.vline(0.0, ZERO_STROKE)
    colours = pressure_colours()
    for (side, sign), side_curves in zip(sides, curves, strict=True):
        for (x, y), colour in zip(side_curves[:-1], colours, strict=True):  # the pressures; the spring after
            axes.line(x, y, Stroke(colour, CURVE_WIDTH_PX))
        x, y = side_curves[-1]
        axes.line(x, y, Stroke(colours[-1], 1.6, (5.0, 3.0)))
        if sustained_kpa is not None:  # linear in pressure: the rated curve scaled
            x, y = side_curves[-2]
            axes.line(x, y * sustained_kpa * PA_PER_KPA / rated, SUSTAINED_STROKE)
        limit_deg = sign * math.degrees(side.limits.limit_rad)
        axes.vline(limit_deg, LIMIT_STROKE)
        # near its limit a pouch's torque is ~0, so the label sits in the empty corner beside the line
        (px, _), = axes.px([limit_deg], [0.0])
        label = f"{limit_deg:+.1f}\N{DEGREE SIGN} {side.limits.binding.replace('_', ' ')}"
        at_y = box[1] + 1.4 * NOTE_PX if sign > 0 else box[3] - 0.6 * NOTE_PX
        canvas.text(px - 4.0 * sign, at_y, label, NOTE_PX, "#4d4d4d", anchor="end" if sign > 0 else "start")
    entries = [LegendEntry(f"{f * rated / PA_PER_KPA:g} kPa", Stroke(c, CURVE_WIDTH_PX))
               for f, c in zip(PRESSURE_FRACTIONS, colours, strict=True)]
    entries.append(LegendEntry("linear, work-equivalent (rated)", Stroke(colours[-1], 1.6, (5.0, 3.0))))
    if sustained_kpa is not None:
        entries.insert(0, LegendEntry(f"{sustained_kpa:.3g} kPa, what the pumps sustain", SUSTAINED_STROKE))
    width, height = legend_size(entries, LEGEND_PX)
    draw_legend(canvas, entries, (box[2] - width - 4.0, box[3] - height - 4.0), LEGEND_PX,
                frame=False)  # the quadrant no pouch uses


def write_joints_png(design: Design, path: Path, footer: str | None = None,
                     sustained_kpa: Mapping[str, float] | None = None) -> None:
    """Write the torque-angle plot of every distinct joint design of ``design`` to ``path`` (PNG);
    ``footer`` is a line of small print under it (the build's stamp); ``sustained_kpa`` each
    joint's pumps' largest sustained pressure, drawn where given."""
    Path(path).write_bytes(joints_canvas(design, footer, sustained_kpa).png())


def joints_canvas(design: Design, footer: str | None = None, sustained_kpa: Mapping[str, float] | None = None) -> Canvas:
    """The torque-angle plot of :func:`write_joints_png` as a drawing (for its SVG)."""
    groups = joint_groups(design, sustained_kpa)
    titles = []
    for names, analysis in groups:
        geom = analysis.geometry
        titles.append(textwrap.fill(
            f"{joint_names_text(names)}: {geom.model.replace('_', ' ')}, pouch {geom.top.length_m * 1e3:g} x "
            f"{geom.top.width_m * 1e3:g} mm, gap {geom.top.gap_m * 1e3:g} mm, h {geom.top.offset_m * 1e3:.3g} mm",
            TITLE_WIDTH_CHARS,
        ))
    heights = [PANEL_SIZE_PX[1] + TITLE_LINE_PX * title.count("\n") for title in titles]
    note = f"top pouch > 0, bottom pouch < 0; tension clamped at {FLAT_CLAMP_CONTRACTION:.0%} contraction near 0\N{DEGREE SIGN}"
    lines = [note] if footer is None else [note, footer]
    canvas = Canvas(PANEL_SIZE_PX[0], sum(heights) + FOOTER_LINE_PX * len(lines) + 4)
    top = 0.0
    for (names, analysis), title, height in zip(groups, titles, heights, strict=True):
        _panel(canvas, top, height, analysis, title, (sustained_kpa or {}).get(names[0]))
        top += height
    for i, line in enumerate(lines):
        canvas.text(6.0, top + FOOTER_LINE_PX * (i + 1) - 2.0, line, NOTE_PX, "#666666")
    return canvas


def write_joints_plot(laminate: Laminate, folder: Path, sustained_kpa: Mapping[str, float] | None = None) -> None:
    """Build step: ``OUT/joints.png``."""
    from laminate.design.provenance import stamp_line

    write_joints_png(laminate.design, Path(folder) / JOINTS_PNG, footer=stamp_line(laminate.design), sustained_kpa=sustained_kpa)
