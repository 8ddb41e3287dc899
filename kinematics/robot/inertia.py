"""Mass, centre of mass and inertia of every link, from the real stacked layers.

Frames and units. Everything here is SI, in the **fabrication frame**: x, y in the laminate plane
(the design's own axes and origin, converted mm -> m), z up out of the top face, and z = 0 at the
mid-plane of the rigid (FR4) layer, the plane every joint axis lies in. Layers stack from
``design.layers`` (top to bottom), each ``thickness_mm * plies`` thick.

What belongs to which link. The rigid layer is cut into the links; the films (pouch layers, and
adhesive where it runs) are continuous across each gap. Every layer is split between the two links
of a joint **at the joint's axis line** (the centre line of the gap): each link owns its rigid piece
plus the half of every gap next to it (:func:`link_cells`). Sensor packages, which span the gap,
are split at the axis line the same way. Each piece is a prism of uniform density: its polygon
(``laminate.material[layer]`` within the link's cell) between its layer's bottom and top heights.

Sensor packages sit in the window the pouch layers leave over each sensor pad, so a package rests
on the outer face of the layers the windows open onto (for the thesis stack: the adhesive) and
stands ``sensor.thickness_mm`` proud of it, on the top and/or bottom face (``sensor.faces``).

Mass properties are exact for the polygons given: area moments by Green's theorem over every ring
(:func:`area_moments`), the prism's thickness term added analytically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.spec import Design
from laminate.layout.base.shapes import polygons
from laminate.layout.layers.paths import Laminate
from laminate.layout.linkage.links import FlatJoint

M_PER_MM = 1e-3

# Display colour of the liquid-metal sensor packages (grey silicone over EGaIn): not a material
# of the stack, so it has no Material.colour.
SENSOR_COLOUR = "#8c8c8c"


@dataclass(frozen=True)
class Solid:
    """A prism of one material: a plane region (mm) extruded between two heights (m)."""

    link: str
    name: str
    """the layer name, or ``sensor_<joint>_<face>`` for a sensor package"""
    region: BaseGeometry
    """(multi)polygon in the fabrication plane, mm"""
    z_bottom_m: float
    z_top_m: float
    density_kg_m3: float
    colour: str
    """#rrggbb"""
    role: str
    """the layer role (pouch, adhesive, rigid) or ``sensor``"""

    @property
    def thickness_m(self) -> float:
        return self.z_top_m - self.z_bottom_m

    @property
    def mass_kg(self) -> float:
        return self.region.area * M_PER_MM**2 * self.thickness_m * self.density_kg_m3


def layer_heights_m(design: Design) -> dict[str, tuple[float, float]]:
    """Layer name -> (bottom, top) height in the fabrication frame, m (z = 0: rigid mid-plane)."""
    layers = design.layers
    rigid = next(i for i, layer in enumerate(layers) if layer.role == "rigid")
    thickness = [layer.total_thickness_mm * M_PER_MM for layer in layers]
    heights: dict[str, tuple[float, float]] = {}
    top = thickness[rigid] / 2.0
    heights[layers[rigid].name] = (-top, top)
    z = top
    for i in range(rigid - 1, -1, -1):
        heights[layers[i].name] = (z, z + thickness[i])
        z += thickness[i]
    z = -thickness[rigid] / 2.0
    for i in range(rigid + 1, len(layers)):
        heights[layers[i].name] = (z - thickness[i], z)
        z -= thickness[i]
    return heights


def stack_faces_m(design: Design) -> tuple[float, float]:
    """(bottom face, top face) heights of the whole stack, m."""
    heights = layer_heights_m(design).values()
    return min(h[0] for h in heights), max(h[1] for h in heights)


def sensor_base_heights_m(design: Design) -> dict[str, float]:
    """Face -> height of the surface a sensor package rests on, m: the outer face of the layers
    between the rigid layer and the first pouch layer outward (the pouch windows open onto it)."""
    layers = design.layers
    heights = layer_heights_m(design)
    rigid = next(i for i, layer in enumerate(layers) if layer.role == "rigid")
    up = rigid
    while up - 1 >= 0 and layers[up - 1].role != "pouch":
        up -= 1
    down = rigid
    while down + 1 < len(layers) and layers[down + 1].role != "pouch":
        down += 1
    return {"top": heights[layers[up].name][1], "bottom": heights[layers[down].name][0]}


def child_half_plane(joint: FlatJoint, reach_mm: float) -> Polygon:
    """The half plane on the child's side of the joint's axis line (a square of ``reach_mm``)."""
    return Polygon([
        joint.to_plane(-reach_mm, 0.0),
        joint.to_plane(reach_mm, 0.0),
        joint.to_plane(reach_mm, reach_mm),
        joint.to_plane(-reach_mm, reach_mm),
    ])


def _reach_mm(laminate: Laminate) -> float:
    minx, miny, maxx, maxy = laminate.sheet.bounds
    return 4.0 * math.hypot(maxx - minx, maxy - miny) + 10.0


def link_cells(laminate: Laminate) -> dict[str, BaseGeometry]:
    """Link name -> the part of the outline that link owns, mm: its rigid piece plus, at each of
    its joints, the half of the gap on its side of the axis line. The cells partition the outline."""
    linkage = laminate.linkage
    cells: dict[str, list[BaseGeometry]] = {link.name: [link.polygon] for link in linkage.links}
    rigid = shapely.union_all([link.polygon for link in linkage.links])
    reach = _reach_mm(laminate)
    for piece in polygons(linkage.outline.difference(rigid)):
        touching = [j for j in linkage.joints if j.chord.intersects(piece)]
        if touching:
            joint = max(touching, key=lambda j: j.chord.intersection(piece).length)
            child = piece.intersection(child_half_plane(joint, reach))
            cells[joint.child].append(child)
            cells[joint.parent].append(piece.difference(child))
        else:  # a sliver no gap runs through: give it to the nearest link
            nearest = min(linkage.links, key=lambda link: (link.polygon.distance(piece), link.name))
            cells[nearest.name].append(piece)
    return {name: shapely.union_all(parts) for name, parts in cells.items()}


def link_solids(laminate: Laminate) -> dict[str, tuple[Solid, ...]]:
    """Link name -> every prism of material it carries: each layer's share, then sensor packages."""
    design = laminate.design
    heights = layer_heights_m(design)
    cells = link_cells(laminate)
    reach = _reach_mm(laminate)
    out: dict[str, list[Solid]] = {name: [] for name in cells}
    for link, cell in cells.items():
        for layer in design.layers:
            region = laminate.material[layer.name].intersection(cell)
            if region.area <= 0.0:
                continue
            material = design.material_of(layer)
            z0, z1 = heights[layer.name]
            out[link].append(Solid(link, layer.name, region, z0, z1, material.density_kg_m3, material.colour, layer.role))
    bases = sensor_base_heights_m(design)
    for (joint_name, face), pad in sorted(laminate.sensor_pads.items()):
        joint = laminate.linkage.joint(joint_name)
        sensor = design.sensor_of(joint.spec)
        t = sensor.thickness_mm * M_PER_MM
        z0, z1 = (bases["top"], bases["top"] + t) if face == "top" else (bases["bottom"] - t, bases["bottom"])
        child = pad.intersection(child_half_plane(joint, reach))
        for link, part in ((joint.parent, pad.difference(child)), (joint.child, child)):
            if part.area > 0.0:
                out[link].append(Solid(link, f"sensor_{joint_name}_{face}", part, z0, z1, sensor.density_kg_m3, SENSOR_COLOUR,
                                       "sensor"))
    return {name: tuple(solids) for name, solids in out.items()}


def area_moments(region: BaseGeometry, ref: tuple[float, float]) -> np.ndarray:
    """[A, Sx, Sy, Sxx, Syy, Sxy] of a (multi)polygon about ``ref``: the integrals of 1, x, y, x^2,
    y^2 and xy over the region, in the units of its coordinates (exact, by Green's theorem)."""
    total = np.zeros(6)
    for piece in polygons(region):
        polygon = shapely.geometry.polygon.orient(piece, 1.0)  # exterior CCW, holes CW
        for ring in (polygon.exterior, *polygon.interiors):
            xy = np.asarray(ring.coords) - np.asarray(ref)
            x0, y0 = xy[:-1, 0], xy[:-1, 1]
            x1, y1 = xy[1:, 0], xy[1:, 1]
            c = x0 * y1 - x1 * y0
            total += [
                c.sum() / 2.0,
                ((x0 + x1) * c).sum() / 6.0,
                ((y0 + y1) * c).sum() / 6.0,
                ((x0 * x0 + x0 * x1 + x1 * x1) * c).sum() / 12.0,
                ((y0 * y0 + y0 * y1 + y1 * y1) * c).sum() / 12.0,
                ((x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c).sum() / 24.0,
            ]
    return total


def solid_inertia(solid: Solid) -> pin.Inertia:
    """The prism's spatial inertia in the fabrication frame (mass kg, COM m, inertia kg m^2)."""
    region = solid.region
    minx, miny, _, _ = region.bounds
    ref = (minx, miny)  # moments about a nearby point keep the arithmetic well conditioned
    a, sx, sy, sxx, syy, sxy = area_moments(region, ref) * np.array([1, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6]) * 1e-6
    h = solid.thickness_m
    rho = solid.density_kg_m3
    mass = rho * h * a
    cx, cy = sx / a, sy / a
    ix2 = sxx - a * cx * cx  # integral of (x - cx)^2 over the area, m^4
    iy2 = syy - a * cy * cy
    ixy = sxy - a * cx * cy
    inertia = rho * h * np.array([
        [iy2 + a * h * h / 12.0, -ixy, 0.0],
        [-ixy, ix2 + a * h * h / 12.0, 0.0],
        [0.0, 0.0, ix2 + iy2],
    ])
    com = np.array([ref[0] * M_PER_MM + cx, ref[1] * M_PER_MM + cy, (solid.z_bottom_m + solid.z_top_m) / 2.0])
    return pin.Inertia(mass, com, inertia)


def link_inertias(laminate: Laminate, solids: dict[str, tuple[Solid, ...]] | None = None) -> dict[str, pin.Inertia]:
    """Link name -> its total spatial inertia in the fabrication frame (flat, rest pose), of
    ``solids`` (:func:`link_solids` of the laminate, made here when not given)."""
    out = {}
    for link, pieces in (solids if solids is not None else link_solids(laminate)).items():
        total = pin.Inertia.Zero()
        for solid in pieces:
            total = total + solid_inertia(solid)
        out[link] = total
    return out


def laminate_mass_kg(laminate: Laminate) -> float:
    """Mass of the whole released part straight from the layers and sensor pads (no split), kg:
    the sum over layers of area x thickness x density, plus every sensor package."""
    design = laminate.design
    total = 0.0
    for layer in design.layers:
        area_m2 = laminate.material[layer.name].area * M_PER_MM**2
        total += area_m2 * layer.total_thickness_mm * M_PER_MM * design.material_of(layer).density_kg_m3
    for (joint_name, _face), pad in laminate.sensor_pads.items():
        sensor = design.sensor_of(laminate.linkage.joint(joint_name).spec)
        total += pad.area * M_PER_MM**2 * sensor.thickness_mm * M_PER_MM * sensor.density_kg_m3
    return total
