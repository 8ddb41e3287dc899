"""``preview.svg`` and ``preview.png``: every layer's paths and the release cut overlaid, legend
by layer and process (the fixture plate is left out: it is not part of the laminate)."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import matplotlib.patches as mpatches
import numpy as np
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from laminate.figures import new_figure, save_figure
from laminate.geometry import RELEASE_LAYER, Circle, Laminate, Path as LaserPath, barb_hole_layers
from laminate.registration import FIXTURE_LAYER

PROCESS_STYLES = {"cut": "-", "cut_bond": "--", "bond": "-", "mark": ":", "film_cut": "-", "bridge_cut": "-"}
PROCESS_WIDTHS = {"cut": 0.8, "cut_bond": 0.8, "bond": 0.6, "mark": 0.6, "film_cut": 0.8, "bridge_cut": 2.0}
RELEASE_COLOUR = "#d62728"
BRIDGE_CUT_COLOUR = "#ff7f0e"  # the release's FR4 cut, apart from its film cut
DRC_LAYER = "DRC"
DRC_COLOUR = "#ff00ff"


def draw_paths(ax: Axes, paths: Iterable[LaserPath], colour: str, style: str, width: float) -> None:
    """One collection for the polylines and one for the circles: a big design has thousands of
    paths, and an artist per path is most of the preview's time."""
    from matplotlib.collections import LineCollection, PatchCollection

    lines, circles = [], []
    for path in paths:
        shape = path.shape
        if isinstance(shape, Circle):
            circles.append(mpatches.Circle(shape.centre, shape.radius_mm))
        else:
            lines.append(np.asarray(shape.coords)[:, :2])
    if circles:
        ax.add_collection(PatchCollection(circles, facecolor="none", edgecolor=colour, linestyle=style, linewidth=width), autolim=False)
    if lines:
        # the caps and joins and the z-order of the lines ax.plot drew
        capstyle = rcParams["lines.solid_capstyle"] if style == "-" else rcParams["lines.dash_capstyle"]
        joinstyle = rcParams["lines.solid_joinstyle"] if style == "-" else rcParams["lines.dash_joinstyle"]
        ax.add_collection(LineCollection(
            lines, colors=colour, linestyles=style, linewidths=width, capstyle=capstyle, joinstyle=joinstyle, zorder=2,
        ), autolim=False)


def draw_drc(ax: Axes, laminate: Laminate, rule_results: tuple | None = None) -> list[Line2D]:
    """Mark each design-rule violation with a disc and its rule's name, as one SVG group with id
    ``DRC``; nothing is drawn when every rule passes (a build only gets here with failures when
    ``--allow-drc-errors`` was given). ``rule_results``: the laminate's, measured here if not given."""
    from matplotlib.collections import PatchCollection

    from laminate.rules import run_rules

    results = rule_results if rule_results is not None else run_rules(laminate)
    failed = [r for r in results if r.status == "fail"]
    if not failed:
        return []
    patches = []
    for result in failed:
        for marker in result.markers:
            patches.append(mpatches.Polygon(list(marker.exterior.coords), closed=True))
        if result.markers:
            c = result.markers[0].centroid
            ax.annotate(result.rule, (c.x, c.y), xytext=(4, 4), textcoords="offset points", fontsize=6, color=DRC_COLOUR, gid=f"{DRC_LAYER}_{result.rule}")
    ax.add_collection(PatchCollection(patches, facecolor=DRC_COLOUR, edgecolor=DRC_COLOUR, alpha=0.45, lw=0.8, gid=DRC_LAYER, zorder=10))
    return [Line2D([], [], color=DRC_COLOUR, marker="o", ls="", label=f"{DRC_LAYER}: {len(failed)} failed rule(s)")]


def layer_colours(laminate: Laminate) -> dict[str, str]:
    colours = {layer.name: laminate.design.material_of(layer).colour for layer in laminate.layers}
    colours[RELEASE_LAYER] = RELEASE_COLOUR
    for _, layer, holes in barb_hole_layers(laminate):  # cut in that layer's outer ply
        colours[holes] = colours[layer]
    return colours


def write_previews(laminate: Laminate, out: Path, rule_results: tuple | None = None) -> None:
    minx, miny, maxx, maxy = laminate.sheet.bounds
    aspect = (maxy - miny) / max(maxx - minx, 1e-9)
    width = 10.0
    figure = new_figure(width, max(3.0, width * aspect) + 1.5)
    ax = figure.add_subplot(1, 1, 1)
    colours = layer_colours(laminate)
    handles = []
    groups: dict[tuple[str, str], list[LaserPath]] = {}
    for path in laminate.paths:
        if path.layer != FIXTURE_LAYER:  # the plate lies under the sheet: not part of the laminate
            groups.setdefault((path.layer, path.process), []).append(path)
    for (layer, process), paths in groups.items():
        style, lw = PROCESS_STYLES[process], PROCESS_WIDTHS[process]
        colour = BRIDGE_CUT_COLOUR if process == "bridge_cut" else colours[layer]
        draw_paths(ax, paths, colour, style, lw)
        handles.append(Line2D([], [], color=colour, ls=style, lw=1.2, label=f"{layer} / {process}"))
    handles += draw_drc(ax, laminate, rule_results)
    ax.set_aspect("equal")
    ax.set_xlim(minx - 2, maxx + 2)
    ax.set_ylim(miny - 2, maxy + 2)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{laminate.design.name}: all layers, as seen from the top face")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, title="layer / process")
    figure.tight_layout()
    save_figure(figure, out / "preview.png", out / "preview.svg")
