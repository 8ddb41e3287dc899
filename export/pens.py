"""Stroke colours: which pen each process is cut with.

Universal Laser Systems drivers pick settings by exact stroke colour from eight pens
(docs/model.md §7); LightBurn makes one layer per colour. Every entity is written with its ACI
colour and its 24-bit true colour (DXF group 420, which wins over ACI where both are read).
"""

from __future__ import annotations

from dataclasses import dataclass

from laminate.design.stack import PathProcess


@dataclass(frozen=True)
class Pen:
    name: str
    rgb: tuple[int, int, int]
    aci: int
    """AutoCAD Color Index nearest the true colour"""

    @property
    def hex(self) -> str:
        return "#{:02x}{:02x}{:02x}".format(*self.rgb)

    @property
    def true_color(self) -> int:
        r, g, b = self.rgb
        return (r << 16) | (g << 8) | b


# The ULS pen order. Orange is (255, 128, 0) in one driver and (255, 102, 0) in another:
# ORANGE_RGB is the one place to change it.
ORANGE_RGB = (255, 128, 0)
ULS_PENS: tuple[Pen, ...] = (
    Pen("black", (0, 0, 0), 7),
    Pen("red", (255, 0, 0), 1),
    Pen("green", (0, 255, 0), 3),
    Pen("yellow", (255, 255, 0), 2),
    Pen("blue", (0, 0, 255), 5),
    Pen("magenta", (255, 0, 255), 6),
    Pen("cyan", (0, 255, 255), 4),
    Pen("orange", ORANGE_RGB, 30),
)
PEN_BY_NAME = {pen.name: pen for pen in ULS_PENS}

# Marks run first, then internal bonds, then the through cuts, so nothing is marked or bonded
# on a piece that has already moved; the release cuts the films first, the bridges last. A ULS
# driver cuts vectors in the order they are drawn whatever their colour, so the files are written
# in this order; LightBurn runs its layers in the order of its Cuts / Layers list, which by
# default follows its palette (C01 blue before C03 green): fabrication.md says how to reorder it.
PROCESS_PENS: dict[PathProcess, Pen] = {
    "mark": PEN_BY_NAME["black"],
    "bond": PEN_BY_NAME["green"],
    "cut": PEN_BY_NAME["red"],
    "cut_bond": PEN_BY_NAME["blue"],
    "film_cut": PEN_BY_NAME["yellow"],
    "bridge_cut": PEN_BY_NAME["orange"],
}
PROCESS_ORDER: tuple[PathProcess, ...] = ("mark", "bond", "cut", "cut_bond", "film_cut", "bridge_cut")
DRC_PEN = PEN_BY_NAME["magenta"]
# The registration layer (holes and frame for placing a job) is drawn in a pen no process uses,
# which the operator sets not to output; it never gets a laser setting.
REGISTRATION_PEN = PEN_BY_NAME["cyan"]
# LightBurn's palette layer each pen lands on when a DXF is imported (docs/model.md §7).
LIGHTBURN_LAYER = {"black": "C00", "blue": "C01", "red": "C02", "green": "C03", "yellow": "C04", "orange": "C05", "cyan": "C06",
                   "magenta": "C07"}
