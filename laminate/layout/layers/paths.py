"""The laid-out laminate, the layout's result: every laser path of every layer, tagged with its
layer, process and kind, beside the linkage, joint layouts and channels it was made from.

:mod:`export` and :mod:`kinematics` read a :class:`Laminate`; :mod:`laminate.layout.layers.assemble`
makes one from the routed channels and :func:`laminate.layout.build.build_laminate` from a design.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shapely.geometry import LinearRing, LineString, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.design.stack import Layer, PathProcess
from laminate.layout.base.frames import Vec
from laminate.layout.lanes.joint_layout import JointLayout
from laminate.layout.linkage.links import FlatLinkage
from laminate.layout.routes.channels import Channel

RELEASE_LAYER = "release"
# Suffix of the layer of a pouch layer's barb holes (barb ports), cut before the plies are pressed.
BARB_HOLES = "_barb_holes"

@dataclass(frozen=True)
class Circle:
    centre: Vec
    radius_mm: float


@dataclass(frozen=True)
class Path:
    """One laser path on one layer with one process: a ring (closed polyline), a circle, or an
    open line (a second seal line, a bridge cut)."""

    layer: str
    process: PathProcess
    shape: LinearRing | Circle | LineString
    kind: str
    """what the path makes: sheet, hole, moat, gap, pouch, seal, window, sensor, release (release_open: a piece
    of it between edge mouths), bridge, leads (the sensor lead mark); on the fixture, hole and stem (a bottom
    barb's clearance hole)"""
    owner: str = ""
    """the joint or link the path belongs to, if any"""


@dataclass(frozen=True)
class Laminate:
    design: Design
    linkage: FlatLinkage
    layouts: dict[str, JointLayout]
    channels: tuple[Channel, ...]
    sheet: Polygon
    holes: tuple[Circle, ...]
    bridges: tuple[Polygon, ...]
    paths: tuple[Path, ...]
    """every layer's paths in stacking order, then the release cut and the fixture plate; cut
    paths kerf-compensated"""
    material: dict[str, BaseGeometry]
    """per stack layer, the material left in the released part, mm^2 (holes, windows and the
    inflating regions already removed)"""
    removed: dict[str, BaseGeometry]
    """per stack layer, the regions the laser cuts out of the sheet"""
    kerf_mm: dict[str, float] = field(default_factory=dict)
    """per layer (and the release film cut, and the fixture), the kerf its cut paths are
    compensated for, mm; the release's bridge cut uses the rigid layer's"""

    @property
    def layers(self) -> tuple[Layer, ...]:
        return self.design.layers

    def channels_on(self, face: str) -> tuple[Channel, ...]:
        """The channels of the pouch layer on ``face`` (top or bottom)."""
        return tuple(c for c in self.channels if c.face == face)

    def paths_of(self, layer: str, process: PathProcess | None = None) -> tuple[Path, ...]:
        return tuple(p for p in self.paths if p.layer == layer and (process is None or p.process == process))

    @property
    def sensor_pads(self) -> dict[tuple[str, str], Polygon]:
        """(joint, face) -> sensor pad polygon."""
        return {(name, face): pad for name, layout in self.layouts.items() for face, pad in layout.sensor_pads.items()}


def barb_hole_layer(layer: str) -> str:
    """The laser layer (and file) of the barb holes cut in a pouch layer's outer ply."""
    return f"{layer}{BARB_HOLES}"


def barb_hole_layers(laminate: Laminate) -> list[tuple[int, str, str]]:
    """(stack position, pouch layer, its barb-hole layer) for every pouch layer with barb holes."""
    used = {p.layer for p in laminate.paths if p.kind == "barb"}
    return [(i, layer.name, barb_hole_layer(layer.name))
            for i, layer in enumerate(laminate.layers, start=1) if barb_hole_layer(layer.name) in used]


def face_of(design: Design, layer: Layer) -> str:
    """``top`` for a layer above the rigid layer, ``bottom`` below it."""
    names = [layer.name for layer in design.layers]
    rigid = [layer.role for layer in design.layers].index("rigid")
    return "top" if names.index(layer.name) < rigid else "bottom"


def face_of_layer(design: Design, layer_name: str) -> str:
    """``top`` for layers above the rigid layer, ``bottom`` below, ``middle`` for the rigid layer."""
    layer = next(s for s in design.layers if s.name == layer_name)
    return "middle" if layer.role == "rigid" else face_of(design, layer)
