"""Registration: the same alignment holes and sheet frame in every file, and the fixture plate.

Every cut file carries, on a DXF layer that never fires (:data:`REGISTRATION_LAYER`), the nominal
alignment holes and a frame :data:`REGISTRATION_FRAME_MARGIN_MM` outside the sheet, outside every
cut of every file: so every file has the same extents and the same holes, and a job placed by
them lands where the last one did.

``cut/fixture.dxf`` is a plate (``fixtures.plate``, acrylic by default) cut once on the laser bed
and left there: its pin holes are cut at the laser coordinates of every layer's alignment holes,
and the sheet outline is scored on it to show where each sheet goes. With pins in its holes the
stacked layers, and so the release cut, sit at the laser coordinates the layers were cut at.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, TypeVar

import shapely
from shapely.geometry import LinearRing, Polygon

from laminate.kerf import hole_radius
from laminate.spec import Design
from laminate.stack import Process

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

# a laminate.geometry.Circle, not imported: geometry imports this module
Hole = TypeVar("Hole", bound="DataclassInstance")

FIXTURE_LAYER = "fixture"
REGISTRATION_LAYER = "registration"
# The frame lies this far outside the sheet: further than half of any kerf the spec allows
# (kerf_mm <= 2 mm), so it is the outermost entity of every file.
REGISTRATION_FRAME_MARGIN_MM = 1.0


def registration_frame(sheet: Polygon) -> Polygon:
    """The frame every file carries on its registration layer, mm."""
    return sheet.buffer(REGISTRATION_FRAME_MARGIN_MM, join_style="mitre")


def fixture_kerf_mm(design: Design) -> float:
    return design.material_library[design.fixtures.plate.material].kerf_mm


def fixture_paths(design: Design, sheet: Polygon, holes: tuple[Hole, ...]) -> list[tuple[Process, Hole | LinearRing, str]]:
    """The plate's pin holes (cut, kerf-compensated) and the sheet outline (scored, nominal)."""
    plate = design.fixtures.plate
    radius = hole_radius(plate.pin_hole_diameter_mm / 2.0, fixture_kerf_mm(design))
    outline = LinearRing(shapely.geometry.polygon.orient(sheet, 1.0).exterior.coords)
    paths: list[tuple[Process, Hole | LinearRing, str]] = [("mark", outline, "sheet")]
    paths += [("cut", dataclasses.replace(hole, radius_mm=radius), "hole") for hole in holes]
    return paths
