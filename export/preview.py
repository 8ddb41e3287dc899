"""``preview.svg`` and ``preview.png``: every layer's paths and the release cut overlaid, as seen
from the top face, legend by layer and process (the fixture plate is left out: it is not part of
the laminate). Both files are one drawing (:class:`drawing.canvas.Canvas`): in the SVG each
layer and process is a group ``<g id="<layer>_<process>">``, and with ``--allow-drc-errors`` the
failed design rules are marked in a group ``DRC`` with a label ``DRC_<rule>`` each."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drawing.axes import Axes, LegendEntry, draw_legend, equal_aspect, legend_size
from drawing.canvas import Canvas, Stroke
from drawing.colours import shade
from laminate.layout.layers.paths import RELEASE_LAYER, Circle, Laminate, barb_hole_layers
from laminate.layout.layers.paths import Path as LaserPath
from laminate.layout.layers.registration import FIXTURE_LAYER

# Line styles per process, px of the 1500 px wide picture: solid cuts, dashed cut-and-bond,
# dotted marks, a wide bridge cut.
PROCESS_WIDTHS_PX = {"cut": 1.6, "cut_bond": 1.6, "bond": 1.2, "mark": 1.2, "film_cut": 1.6, "bridge_cut": 4.0}
PROCESS_DASHES_PX: dict[str, tuple[float, ...]] = {"cut_bond": (6.0, 3.0), "mark": (1.5, 2.5)}
RELEASE_COLOUR = "#d62728"
BRIDGE_CUT_COLOUR = "#ff7f0e"  # the release's FR4 cut, apart from its film cut
DRC_LAYER = "DRC"
DRC_COLOUR = "#ff00ff"
DRC_OPACITY = 0.45
LOWER_SHADE = 0.45
"""How far towards black a layer is drawn whose material colour a layer above it has (the bottom
pouch under the top one): far enough to tell the faces apart where their welds cross, not so far
that the colour's material is lost."""

WIDTH_PX = 1500
MARGIN_PX = {"left": 80.0, "top": 45.0, "bottom": 60.0, "gap": 20.0, "right": 12.0}
PLOT_HEIGHT_PX = (300.0, 1500.0)
"""Fewest and most pixels of the drawing's height (a long chain is a thin strip, a tall outline
is scaled to fit)."""
FRAME_MARGIN_MM = 2.0
TICK_PX, LEGEND_PX, TITLE_PX = 12.0, 11.0, 16.0


def process_stroke(colour: str, process: str) -> Stroke:
    return Stroke(colour, PROCESS_WIDTHS_PX[process], PROCESS_DASHES_PX.get(process, ()))


def layer_colours(laminate: Laminate) -> dict[str, str]:
    """Each layer's colour: its material's, and for a layer below one already drawn in that colour
    (the bottom pouch under the top one, the bottom adhesive) a darker shade of it, so the two
    faces are told apart; the release cut's own, barb holes in their layer's."""
    colours: dict[str, str] = {}
    above: list[str] = []  # the material colours of the layers above, top first
    for stacked in laminate.layers:  # top to bottom
        colour = laminate.design.material_of(stacked).colour.lower()
        repeats = above.count(colour)
        above.append(colour)
        colours[stacked.name] = shade(colour, 1.0 - (1.0 - LOWER_SHADE) ** repeats)
    colours[RELEASE_LAYER] = RELEASE_COLOUR
    for _, layer, holes in barb_hole_layers(laminate):  # cut in that layer's outer ply
        colours[holes] = colours[layer]
    return colours


def draw_paths(axes: Axes, paths: list[LaserPath], stroke: Stroke, group: str) -> None:
    """The polylines and the circles of ``paths`` in the ``group``."""
    lines, centres, radii = [], [], []
    for path in paths:
        shape = path.shape
        if isinstance(shape, Circle):
            centres.append(shape.centre)
            radii.append(shape.radius_mm)
        else:
            lines.append(np.asarray(shape.coords)[:, :2])
    if lines:  # one transform for all of them
        mm = np.concatenate(lines)
        axes.canvas.lines(np.split(axes.px(mm[:, 0], mm[:, 1]), np.cumsum([len(line) for line in lines])[:-1]), stroke, group)
    if centres:
        px_per_mm = (axes.box[2] - axes.box[0]) / (axes.xlim[1] - axes.xlim[0])
        at = np.array(centres)
        axes.canvas.circles(axes.px(at[:, 0], at[:, 1]), np.array(radii) * px_per_mm, stroke, group)


def draw_drc(axes: Axes, laminate: Laminate, rule_results: tuple | None = None) -> list[LegendEntry]:
    """Mark each design-rule violation with a translucent disc (group ``DRC``) and its rule's name
    (group ``DRC_<rule>``); nothing is drawn when every rule passes (a build only gets here with
    failures when ``--allow-drc-errors`` was given). ``rule_results``: the laminate's, measured
    here if not given."""
    from laminate.rules import run_rules

    results = rule_results if rule_results is not None else run_rules(laminate)
    failed = [r for r in results if r.status == "fail"]
    if not failed:
        return []
    rings = [axes.px(*np.asarray(m.exterior.coords)[:-1, :2].T) for r in failed for m in r.markers]
    axes.canvas.polygons(rings, DRC_COLOUR, DRC_OPACITY, Stroke(DRC_COLOUR, 1.6, opacity=DRC_OPACITY), group=DRC_LAYER)
    for result in failed:
        if result.markers:
            c = result.markers[0].centroid
            (x, y), = axes.px([c.x], [c.y])
            axes.canvas.text(x + 8.0, y - 8.0, result.rule, LEGEND_PX, DRC_COLOUR, group=f"{DRC_LAYER}_{result.rule}")
    return [LegendEntry(f"{DRC_LAYER}: {len(failed)} failed rule(s)", marker_colour=DRC_COLOUR)]


def _path_groups(laminate: Laminate) -> dict[tuple[str, str], list[LaserPath]]:
    groups: dict[tuple[str, str], list[LaserPath]] = {}
    for path in laminate.paths:
        if path.layer != FIXTURE_LAYER:  # the plate lies under the sheet: not part of the laminate
            groups.setdefault((path.layer, path.process), []).append(path)
    return groups


def preview_canvas(laminate: Laminate, rule_results: tuple | None = None, colours: dict[str, str] | None = None) -> Canvas:
    """The preview drawing: the sheet's paths to scale (mm axes), the legend on the right.
    ``colours``: layer name -> ``#rrggbb`` (default :func:`layer_colours`, each material's own)."""
    groups = _path_groups(laminate)
    colours = colours if colours is not None else layer_colours(laminate)
    strokes = {key: process_stroke(BRIDGE_CUT_COLOUR if key[1] == "bridge_cut" else colours[key[0]], key[1]) for key in groups}
    entries = [LegendEntry(f"{layer} / {process}", stroke) for (layer, process), stroke in strokes.items()]
    failed = any(r.status == "fail" for r in rule_results) if rule_results is not None else True
    axes = plan_axes(laminate.sheet.bounds, legend_size(entries + [LegendEntry("DRC: 99 failed rule(s)")] * failed, LEGEND_PX,
                                                        "layer / process"))
    for (layer, process), paths in groups.items():
        draw_paths(axes, paths, strokes[layer, process], f"{layer}_{process}")
    entries += draw_drc(axes, laminate, rule_results)
    axes.frame("x (mm)", "y (mm)", f"{laminate.design.name}: all layers, as seen from the top face",
               size_px=TICK_PX, title_px=TITLE_PX)
    draw_legend(axes.canvas, entries, (axes.box[2] + MARGIN_PX["gap"], axes.box[1]), LEGEND_PX, "layer / process")
    return axes.canvas


def plan_axes(bounds: tuple[float, float, float, float], legend: tuple[float, float], below_px: float = 0.0) -> Axes:
    """A canvas with mm axes to scale showing ``bounds`` (min x, min y, max x, max y, mm), room
    on the right for a legend ``legend`` (width, height, px) and ``below_px`` under the axes."""
    legend_w, legend_h = legend
    minx, miny, maxx, maxy = bounds
    xlim = (minx - FRAME_MARGIN_MM, maxx + FRAME_MARGIN_MM)
    ylim = (miny - FRAME_MARGIN_MM, maxy + FRAME_MARGIN_MM)
    m = MARGIN_PX
    plot_w = WIDTH_PX - m["left"] - m["gap"] - legend_w - m["right"]
    plot_h = min(max(plot_w * (ylim[1] - ylim[0]) / (xlim[1] - xlim[0]), PLOT_HEIGHT_PX[0]), PLOT_HEIGHT_PX[1])
    plot_h = max(plot_h, legend_h)
    box = (m["left"], m["top"], m["left"] + plot_w, m["top"] + plot_h)
    canvas = Canvas(WIDTH_PX, int(np.ceil(m["top"] + plot_h + m["bottom"] + below_px)))
    return Axes(canvas, box, *equal_aspect(box, xlim, ylim))


def write_previews(laminate: Laminate, out: Path, rule_results: tuple | None = None) -> None:
    """Build step: ``OUT/preview.svg`` and ``OUT/preview.png``."""
    canvas = preview_canvas(laminate, rule_results)
    (out / "preview.svg").write_text(canvas.svg(), encoding="utf-8")
    (out / "preview.png").write_bytes(canvas.png())
