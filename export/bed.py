"""What lies on the laser bed under each job, and the focus height: how far the top of the material
stands above the bed. The fixture plate is cut on the bed and stays there for every later job,
so every later job's material lies on it, on a backing sheet that keeps the beam (and any
exposed adhesive) off the plate; a laser that focuses by thickness (ULS) must be given that
height, not the material's own thickness.

The backings are not in the thesis: each is a named assumption below, to be checked on scrap.
"""

from __future__ import annotations

from dataclasses import dataclass

from laminate.design.spec import Design
from laminate.design.stack import Layer
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate, barb_hole_layers
from laminate.layout.layers.registration import FIXTURE_LAYER


@dataclass(frozen=True)
class Backing:
    """A sacrificial sheet laid on the fixture plate under a job."""

    name: str
    what: str
    thickness_mm: float


# Plain 80 g/m^2 copy paper is about 0.1 mm thick. Under the films and the adhesive (whose cuts
# barely mark it) it keeps the bottom ply from welding to the plate and the beam off it.
PAPER = Backing("paper", "a sheet of plain 80 g/m2 copy paper (about 0.1 mm)", 0.10)
# FR4's Table 1 cut (40 % power at 5 % speed) is the hottest job; a 300 g/m^2 card (about
# 0.4 mm) under it takes what comes through the FR4, so no beam reaches the plate's pin-hole
# walls, which every layer's alignment-hole cut runs over (assumption: replace it when burnt through).
CARD = Backing("card", "a sheet of 300 g/m2 card (about 0.4 mm)", 0.40)
# The release's backing is paper, which the pins pierce so it registers with the stack; the bridge
# cut (FR4's setting) may mark the plate through it under each bridge, far from the pin holes.
BACKING_OF_ROLE = {"pouch": PAPER, "adhesive": PAPER, "rigid": CARD, "release": PAPER}


@dataclass(frozen=True)
class Bed:
    """One job's bed: the plate (none for the fixture job, which cuts it), the backing on it, and
    the material on the backing, mm."""

    plate_mm: float
    backing: Backing | None
    material_mm: float

    @property
    def focus_height_mm(self) -> float:
        """Height of the material's top above the laser bed, mm: the thickness to enter."""
        return self.plate_mm + (self.backing.thickness_mm if self.backing else 0.0) + self.material_mm


def layer_material_mm(design: Design, layer: Layer) -> float:
    """What a layer's sheet measures as it goes on the bed, mm: its plies, and for an adhesive
    its liner(s) too."""
    thickness = layer.total_thickness_mm
    if layer.role == "adhesive":
        thickness += design.material_of(layer).liner_of_adhesive().total_thickness_mm
    return thickness


def stack_mm(design: Design) -> float:
    """The bonded stack at the release, mm: every layer, no liner (each came off as the next
    layer went on)."""
    return sum(layer.total_thickness_mm for layer in design.layers)


def bed_of(laminate: Laminate, file_layer: str) -> Bed:
    """The bed of the job that cuts ``file_layer`` (a stack layer, a barb-hole layer, the release
    or the fixture)."""
    design = laminate.design
    plate = design.fixtures.plate.thickness_mm
    if file_layer == FIXTURE_LAYER:
        return Bed(0.0, None, plate)
    if file_layer == RELEASE_LAYER:
        return Bed(plate, BACKING_OF_ROLE["release"], stack_mm(design))
    barbs = {holes: pouch for _, pouch, holes in barb_hole_layers(laminate)}
    if file_layer in barbs:  # one ply alone, before pressing
        ply = next(layer for layer in design.layers if layer.name == barbs[file_layer])
        return Bed(plate, PAPER, ply.thickness_mm)
    layer = next(layer for layer in design.layers if layer.name == file_layer)
    return Bed(plate, BACKING_OF_ROLE[layer.role], layer_material_mm(design, layer))


def coupon_bed(design: Design, material: str, thickness_mm: float) -> Bed:
    """The bed of the coupon's pieces cut from ``material`` at ``thickness_mm`` (its plies): a
    scrap of the plate's stock on the bed itself, or a scrap on paper on the fixture plate (an
    adhesive with its liner(s))."""
    plate = design.fixtures.plate
    if material == plate.material:
        return Bed(0.0, None, plate.thickness_mm)
    adhesive = any(layer.role == "adhesive" for layer in design.layers if layer.material == material)
    liner = design.material_library[material].liner_of_adhesive().total_thickness_mm if adhesive else 0.0
    return Bed(plate.thickness_mm, PAPER, thickness_mm + liner)
