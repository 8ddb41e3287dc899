"""Registration: the same alignment holes and sheet frame in every file, and the fixture plate.

Every cut file carries, on a DXF layer that never fires (:data:`REGISTRATION_LAYER`), the nominal
alignment holes and a frame :data:`REGISTRATION_FRAME_MARGIN_MM` outside the sheet, outside every
cut of every file: so every file has the same extents and the same holes, and a job placed by
them lands where the last one did.

``cut/fixture.dxf`` is a plate (``fixtures.plate``, acrylic by default) cut once on the laser bed
and left there: its pin holes are cut at the laser coordinates of every layer's alignment holes,
and the sheet outline is scored on it to show where each sheet goes. With pins in its holes the
stacked layers, and so the release cut, sit at the laser coordinates the layers were cut at.
With barb ports on the bottom face the plate also has a clearance hole under each of their stems,
which stand out below the stack while it is built and released.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, TypeVar

import shapely
from shapely.geometry import LinearRing, Polygon

from laminate.design.spec import Design
from laminate.design.stack import Process
from laminate.layout.layers.kerf import hole_radius

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

# a laminate.layout.layers.paths.Circle, not imported: assemble, which imports this module, makes them
Hole = TypeVar("Hole", bound="DataclassInstance")

FIXTURE_LAYER = "fixture"
REGISTRATION_LAYER = "registration"
# The frame lies this far outside the sheet: further than half of any kerf the spec allows
# (kerf_mm <= 2 mm), so it is the outermost entity of every file.
REGISTRATION_FRAME_MARGIN_MM = 1.0
# A bottom barb's stem drops into a hole this much wider than the stem, so the stack lies flat
# however the stem sits in its ply (assumption).
BARB_STEM_CLEARANCE_MM = 1.0


def registration_frame(sheet: Polygon) -> Polygon:
    """The frame every file carries on its registration layer, mm."""
    return sheet.buffer(REGISTRATION_FRAME_MARGIN_MM, join_style="mitre")


def fixture_kerf_mm(design: Design) -> float:
    return design.material_library[design.fixtures.plate.material].kerf_mm


def fixture_paths(design: Design, sheet: Polygon, holes: tuple[Hole, ...],
                  stems: tuple[Hole, ...] = ()) -> list[tuple[Process, Hole | LinearRing, str]]:
    """The plate's pin holes (cut, kerf-compensated), a clearance hole under each bottom barb
    stem in ``stems`` (cut, ``BARB_STEM_CLEARANCE_MM`` wider than the stem) and the sheet
    outline (scored, nominal)."""
    plate = design.fixtures.plate
    kerf = fixture_kerf_mm(design)
    radius = hole_radius(plate.pin_hole_diameter_mm / 2.0, kerf)
    outline = LinearRing(shapely.geometry.polygon.orient(sheet, 1.0).exterior.coords)
    paths: list[tuple[Process, Hole | LinearRing, str]] = [("mark", outline, "sheet")]
    paths += [("cut", dataclasses.replace(hole, radius_mm=radius), "hole") for hole in holes]
    clear = hole_radius((design.ports.barb_od_mm + BARB_STEM_CLEARANCE_MM) / 2.0, kerf)
    paths += [("cut", dataclasses.replace(stem, radius_mm=clear), "stem") for stem in stems]
    return paths
