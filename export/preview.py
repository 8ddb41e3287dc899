"""``preview.svg`` and ``preview.png``: every layer's paths overlaid, legend by layer and process."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import matplotlib.patches as mpatches
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from export.plotting import new_figure, save_figure
from laminate.geometry import RELEASE_LAYER, Circle, Laminate, Path as LaserPath

PROCESS_STYLES = {"cut": "-", "cut_bond": "--", "bond": "-", "mark": ":"}
PROCESS_WIDTHS = {"cut": 0.8, "cut_bond": 0.8, "bond": 0.6, "mark": 0.6}
RELEASE_COLOUR = "#d62728"


def draw_paths(ax: Axes, paths: Iterable[LaserPath], colour: str, style: str, width: float) -> None:
    for path in paths:
        shape = path.shape
        if isinstance(shape, Circle):
            ax.add_patch(mpatches.Circle(shape.centre, shape.radius_mm, fill=False, ec=colour, ls=style, lw=width))
        else:
            x, y = shape.xy
            ax.plot(x, y, color=colour, ls=style, lw=width)


def layer_colours(laminate: Laminate) -> dict[str, str]:
    colours = {layer.name: laminate.design.material_of(layer).colour for layer in laminate.layers}
    colours[RELEASE_LAYER] = RELEASE_COLOUR
    return colours


def write_previews(laminate: Laminate, out: Path) -> None:
    minx, miny, maxx, maxy = laminate.sheet.bounds
    aspect = (maxy - miny) / max(maxx - minx, 1e-9)
    width = 10.0
    figure = new_figure(width, max(3.0, width * aspect) + 1.5)
    ax = figure.add_subplot(1, 1, 1)
    colours = layer_colours(laminate)
    handles = []
    groups: dict[tuple[str, str], list[LaserPath]] = {}
    for path in laminate.paths:
        groups.setdefault((path.layer, path.process), []).append(path)
    for (layer, process), paths in groups.items():
        style, lw = PROCESS_STYLES[process], PROCESS_WIDTHS[process]
        draw_paths(ax, paths, colours[layer], style, lw)
        handles.append(Line2D([], [], color=colours[layer], ls=style, lw=1.2, label=f"{layer} / {process}"))
    ax.set_aspect("equal")
    ax.set_xlim(minx - 2, maxx + 2)
    ax.set_ylim(miny - 2, maxy + 2)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{laminate.design.name}: all layers, as seen from the top face")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, title="layer / process")
    figure.tight_layout()
    save_figure(figure, out / "preview.png", out / "preview.svg")
