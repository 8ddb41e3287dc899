"""The layered laminate: every laser path of every layer, tagged with its layer and process.

``build_laminate(design)`` is the one entry point: a pure function from the validated design to an
immutable :class:`Laminate`. It knows nothing of files; :mod:`export` and :mod:`kinematics` read it.
It runs the geometry stages once each, in order, each a pure function of the one before's frozen
result: the flat linkage (:mod:`laminate.linkage`), the joint regions
(:mod:`laminate.joint_regions`), the lane plan of ports, corridors and pouch places
(:mod:`laminate.lanes`, :mod:`laminate.ports`, :mod:`laminate.joint_layout`), the routes
(:mod:`laminate.channels`), then the layers here (with :mod:`laminate.bridges`).

Per layer role (see docs/model.md §1):

- rigid (FR4): the sheet outline and alignment holes are cut; the links are freed from the frame
  by a moat cut all round the part, interrupted by bridges, and from each other by the gaps;
  sensor placement is marked, with a triangle at the pad's parent-side edge where the leads leave
  it (:func:`lead_mark`).
- adhesive: everything the rigid layer keeps, less every pouch's inflating region, so the pouch
  ends and the sensor pads are bonded to the links and no pouch is glued shut, and less every
  port's tube zone (a mouth's insertion depth by its width and welds, a barb pad and its weld:
  :func:`laminate.port_shapes.tube_zone`), so both plies are free round each tube; the bottom
  adhesive also less the bottom sensor windows (:func:`bottom_windows`), so no bare adhesive
  faces the plate.
- pouch (two TPU plies): the sheet outline, alignment holes and a window over each sensor pad are
  cut and bonded; each pouch's interior with its channel and port pad is bounded by a bond line.
- release: the part outline through the films of the bonded stack once it is assembled, and the
  whole stack across each bridge (:mod:`laminate.release`).
- fixture: the plate left on the laser bed, with the pin holes and the sheet outline
  (:mod:`laminate.registration`).

Kerf compensation: the laser burns half its kerf either side of a path, so every cut path of a
layer is offset by half that layer's material kerf to make parts come out at nominal size:
removed regions (moat, gaps, windows, adhesive cut-outs) shrink, the sheet outline grows and
hole circles shrink; bond and mark paths are not offset (they cut nothing away). The release
film cut grows the outline by half the films' kerf, its bridge cuts by half the rigid layer's
(see :mod:`laminate.release`). A kerf of 0 gives exactly the uncompensated paths. ``material``
and ``removed`` stay nominal.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import shapely
from shapely.geometry import LinearRing, LineString, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.bridges import moat_outer, place_bridges
from laminate.channels import Channel, Routes, check_channel_sizes, route_channels
from laminate.joint_layout import JointLayout
from laminate.joint_regions import WINDOW_CLEARANCE_MM, build_regions
from laminate.kerf import MITRE_LIMIT, grow_kept, hole_radius, shrink_removed
from laminate.lanes import plan_lanes
from laminate.linkage import FlatLinkage, Vec, build_linkage
from laminate.registration import FIXTURE_LAYER, fixture_kerf_mm, fixture_paths
from laminate.release import FILM_CUT, release_kerfs_mm, release_paths
from laminate.seals import second_seal_lines
from laminate.spec import Design
from laminate.stack import Layer, PathProcess

RELEASE_LAYER = "release"
# Suffix of the layer of a pouch layer's barb holes (barb ports), cut before the plies are pressed.
BARB_HOLES = "_barb_holes"
# Fraction of the top edge at which the fourth alignment hole sits: anything but 0, 0.5 and 1
# breaks every symmetry of the sheet, so a flipped or turned layer cannot be pinned.
ASYMMETRIC_HOLE_FRACTION = 0.35
# The sensor lead mark on the rigid layer: a triangle this far inside the pad's parent-side edge,
# this deep and twice this wide, mm: large enough to see through the window, small beside the pad.
LEAD_MARK_INSET_MM = 0.5
LEAD_MARK_DEPTH_MM = 1.0
LEAD_MARK_HALF_WIDTH_MM = 0.6
# Adhesive left between two tube zones narrower than this many of the adhesive's least webs is
# cut away with them: a web that thin (a barb column's pads stand a bond apart) tears when the
# liner is peeled, and it would hold the plies beside the tube anyway.
ZONE_MERGE_WEBS = 2.0
# Adhesive a tube zone leaves beside it (at a corner, between a zone and the outline) narrower
# than the least web times this is cut away with the zone: the rules warn within 10 % of a limit.
ZONE_SLIVER_WEBS = 1.1
# A sliver smaller than this is round-off of an opening at a corner, not adhesive, mm^2.
ZONE_SLIVER_AREA_MM2 = 1e-4
# ... and it touches a zone when it lies within this of it, mm (the difference's round-off).
ZONE_SLIVER_TOUCH_MM = 1e-6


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


def polygons(geometry: BaseGeometry) -> list[Polygon]:
    """The polygons of a (multi)polygon or collection, largest first then by position."""
    if geometry.is_empty:
        return []
    if isinstance(geometry, Polygon):
        return [geometry]
    out = [g for part in getattr(geometry, "geoms", []) for g in polygons(part)]
    return sorted(out, key=lambda p: (-round(p.area, 6), round(p.bounds[0], 6), round(p.bounds[1], 6)))


def rings(geometry: BaseGeometry) -> list[LinearRing]:
    """Every boundary ring of a (multi)polygon, normalised: exteriors CCW, holes CW."""
    out = []
    for piece in polygons(geometry):
        polygon = shapely.geometry.polygon.orient(piece, 1.0)
        out.append(LinearRing(polygon.exterior.coords))
        out.extend(LinearRing(interior.coords) for interior in polygon.interiors)
    return out


def _sheet(design: Design, linkage: FlatLinkage) -> Polygon:
    minx, miny, maxx, maxy = linkage.outline.bounds
    border = design.fixtures.moat_mm + design.fixtures.frame_margin_mm
    return shapely.box(minx - border, miny - border, maxx + border, maxy + border)


def alignment_holes(design: Design, sheet: Polygon) -> tuple[Circle, ...]:
    """Four holes in the frame, in a pattern that no flip or turn of the sheet maps onto itself."""
    minx, miny, maxx, maxy = sheet.bounds
    inset = design.fixtures.frame_margin_mm / 2.0
    x0, y0, x1, y1 = minx + inset, miny + inset, maxx - inset, maxy - inset
    r = design.fixtures.alignment_hole_diameter_mm / 2.0
    centres = [(x0, y0), (x1, y0), (x0, y1), (x0 + ASYMMETRIC_HOLE_FRACTION * (x1 - x0), y1)]
    return tuple(Circle((float(x), float(y)), r) for x, y in centres)


def build_laminate(design: Design) -> Laminate:
    """Every layer's geometry for ``design``. Raises :class:`~laminate.errors.DesignError` (a
    :class:`~laminate.layout_shortfalls.LayoutError`, naming every joint or channel that does not
    fit, from the lane plan or the routes; :func:`laminate.shortfall.build_explained` adds the fixes).

    The stages run once each, in order, each from the last one's frozen result: the flat
    linkage, the joint regions, the lane plan (ports, corridors, pouch places), the routes
    (channels), then the layers here. Channel sizes the films' rules refuse are refused first."""
    check_channel_sizes(design)
    linkage = build_linkage(design)
    regions = build_regions(design, linkage)
    plan = plan_lanes(regions)
    routes = route_channels(plan)
    return build_layers(routes)


def build_layers(routes: Routes) -> Laminate:
    """Every layer's paths from the routed channels."""
    plan = routes.plan
    design = plan.design
    linkage = plan.linkage
    layouts = plan.layouts
    channels = routes.channels
    sheet = _sheet(design, linkage)
    holes = alignment_holes(design, sheet)
    bridges = place_bridges(design, linkage, mouth_room(design, linkage.outline, channels))
    outline = linkage.outline
    moat = moat_outer(design, outline)
    gaps = shapely.union_all([joint.gap for joint in linkage.joints]).intersection(moat)
    links = shapely.union_all([link.polygon for link in linkage.links])
    interiors = shapely.union_all([layout.pouch_interior for layout in layouts.values()])
    zones = _tube_zones(design, channels, moat, links.difference(interiors))

    rigid_removed = shapely.union_all([moat.difference(outline).difference(shapely.union_all(bridges)), gaps])
    paths: list[Path] = []
    material: dict[str, BaseGeometry] = {}
    removed: dict[str, BaseGeometry] = {}
    kerfs: dict[str, float] = {}
    adhesive: dict[str, BaseGeometry] = {}
    for layer in design.layers:
        name = layer.name
        layer_material = design.material_of(layer)
        kerf = kerfs[name] = layer_material.kerf_mm
        cut: PathProcess = "cut_bond" if layer.role == "pouch" else "cut"
        paths.append(Path(name, cut, _ring(grow_kept(sheet, kerf)), "sheet"))
        paths += [Path(name, cut, Circle(h.centre, hole_radius(h.radius_mm, kerf)), "hole") for h in holes]
        if layer.role == "pouch":
            face = _face(design, layer)
            face_windows = {
                joint: pad.buffer(WINDOW_CLEARANCE_MM, join_style="mitre")
                for (joint, pad_face), pad in sorted(_pads(layouts).items()) if pad_face == face
            }
            for joint, window in face_windows.items():
                paths += [Path(name, "cut_bond", r, "window", joint) for r in rings(shrink_removed(window, kerf))]
            mine = tuple(c for c in channels if c.face == face)
            for channel in mine:
                region = shapely.union_all([layouts[channel.joint].pouch_bonds[face], channel.polygon, channel.port])
                paths += [Path(name, "bond", r, "pouch", channel.joint) for r in rings(region)]
            paths += [Path(name, "bond", line, "seal", joint) for joint, line in second_seal_lines(layouts, mine)]
            if "mark" in layer_material.laser:  # a material that cannot be marked gets no labels
                for channel in mine:
                    if channel.label is not None:
                        paths += [Path(name, "mark", r, "label", channel.joint) for r in rings(channel.label)]
            barbs = [c for c in mine if c.hole is not None]
            if barbs:  # cut in the outer ply alone, before the plies are pressed, to the sheet's size
                holes_layer = barb_hole_layer(name)
                kerfs[holes_layer] = kerf
                radius = hole_radius(design.ports.barb_od_mm / 2.0, kerf)
                paths += [Path(holes_layer, "cut", Circle(c.port_centre, radius), "barb", c.joint) for c in barbs]
                paths.append(Path(holes_layer, "cut", _ring(grow_kept(sheet, kerf)), "sheet"))
            removed[name] = shapely.union_all(list(face_windows.values()))
            material[name] = outline.difference(removed[name])
        elif layer.role == "adhesive":
            if not adhesive:  # every adhesive layer cuts the same region: made once
                adhesive["cut"] = shapely.union_all([rigid_removed, interiors, zones])
                adhesive["material"] = links.difference(shapely.union_all([interiors, zones]))
            cut_out, kept = adhesive["cut"], adhesive["material"]
            windows = bottom_windows(layouts) if _face(design, layer) == "bottom" else Polygon()
            if not windows.is_empty:  # nothing sticky faces the plate while the stack is built and released
                cut_out, kept = cut_out.union(windows), kept.difference(windows)
            paths += [Path(name, "cut", r, "adhesive") for r in rings(shrink_removed(cut_out, kerf))]
            removed[name] = cut_out
            material[name] = kept
        else:
            paths += [Path(name, "cut", r, "moat") for r in rings(shrink_removed(rigid_removed, kerf))]
            # both faces' pads share one plan; the duplicate mark is dropped by _unique
            for (joint, _), pad in sorted(_pads(layouts).items()):
                paths.append(Path(name, "mark", _ring(pad), "sensor", joint))
                paths.append(Path(name, "mark", _ring(lead_mark(layouts[joint], pad)), "leads", joint))
            removed[name] = rigid_removed
            material[name] = links
    kerfs[RELEASE_LAYER] = release_kerfs_mm(design)[FILM_CUT]
    mouths = edge_mouths(outline, channels)  # the film cut stops short of each
    paths += [Path(RELEASE_LAYER, process, shape, kind)
              for process, shape, kind in release_paths(design, outline, bridges, mouths)]
    kerfs[FIXTURE_LAYER] = fixture_kerf_mm(design)
    stems = tuple(Circle(c.port_centre, design.ports.barb_od_mm / 2.0) for c in channels
                  if c.hole is not None and c.face == "bottom")
    paths += [Path(FIXTURE_LAYER, process, shape, kind)
              for process, shape, kind in fixture_paths(design, sheet, holes, stems)]
    return Laminate(
        design=design,
        linkage=linkage,
        layouts=layouts,
        channels=channels,
        sheet=sheet,
        holes=holes,
        bridges=bridges,
        paths=tuple(_unique(paths)),
        material=material,
        removed=removed,
        kerf_mm=kerfs,
    )


def lead_mark(layout: JointLayout, pad: Polygon) -> Polygon:
    """A small triangle marked inside the sensor pad at its parent-link edge, pointing out of it:
    the sensor's leads leave the pad there and run along the parent link, off the gap."""
    joint = layout.joint
    local = [joint.to_local(p) for p in pad.exterior.coords]
    s_mid = (min(s for s, _ in local) + max(s for s, _ in local)) / 2.0
    edge = min(t for _, t in local)
    inset, depth, half = LEAD_MARK_INSET_MM, LEAD_MARK_DEPTH_MM, LEAD_MARK_HALF_WIDTH_MM
    corners = [(s_mid, edge + inset), (s_mid + half, edge + inset + depth), (s_mid - half, edge + inset + depth)]
    (ox, oy), (ax, ay), (nx, ny) = joint.origin, joint.axis, joint.normal
    return Polygon([(ox + s * ax + t * nx, oy + s * ay + t * ny) for s, t in corners])


def bottom_windows(layouts: dict[str, JointLayout]) -> BaseGeometry:
    """The bottom face's sensor windows, which the bottom adhesive is cut away under: through
    them it would face the plate, bare, while the stack is built and released. Each cut-out,
    kept on its liner(s), is the patch that later bonds the sensor in its window."""
    windows = [pad.buffer(WINDOW_CLEARANCE_MM, join_style="mitre") for (_, face), pad in sorted(_pads(layouts).items())
               if face == "bottom"]
    return shapely.union_all(windows) if windows else Polygon()


def edge_mouths(outline: Polygon, channels: tuple[Channel, ...]) -> tuple[Polygon, ...]:
    """The ports that run out past the outline: the edge mouths (none for barb pads)."""
    return tuple(c.port for c in channels if not outline.covers(c.port))


def _tube_zones(design: Design, channels: tuple[Channel, ...], moat: Polygon, glued: BaseGeometry) -> BaseGeometry:
    """What every adhesive layer (``glued`` before the zones) loses round the ports: every face's
    tube zones, two zones less than :data:`ZONE_MERGE_WEBS` least webs apart cut as one with the
    hull of the pair (the web between them goes, and no narrow neck of cut is left), and the
    slivers they leave (:func:`_zone_slivers`), past the outline only as far as the moat."""
    zones = [c.tube_zone for c in channels if c.tube_zone is not None]
    webs = [design.material_of(layer).rules.min_web_mm for layer in design.layers if layer.role == "adhesive"]
    if not zones or not webs:
        return Polygon()
    left, right = shapely.STRtree(zones).query(zones, predicate="dwithin", distance=ZONE_MERGE_WEBS * max(webs))
    hulls = [shapely.union(zones[i], zones[j]).convex_hull for i, j in zip(left, right, strict=True) if i < j]
    cut = shapely.union_all(zones + hulls)
    return shapely.union(cut, _zone_slivers(cut, glued, max(webs))).intersection(moat)


def _zone_slivers(zones: BaseGeometry, glued: BaseGeometry, web_mm: float) -> BaseGeometry:
    """The adhesive the zones leave narrower than :data:`ZONE_SLIVER_WEBS` least webs beside
    them (a wedge at a corner where one face's mouths stand on one edge and the other's on the
    next): what an opening of the rest by that width loses, in the pieces that touch a zone."""
    rest = glued.difference(zones)
    half = ZONE_SLIVER_WEBS * web_mm / 2.0
    eroded = rest.buffer(-half, join_style="mitre", mitre_limit=MITRE_LIMIT)
    opened = eroded.buffer(half, join_style="mitre", mitre_limit=MITRE_LIMIT)
    thin = [p for p in polygons(rest.difference(opened))
            if p.area > ZONE_SLIVER_AREA_MM2 and shapely.dwithin(p, zones, ZONE_SLIVER_TOUCH_MM)]
    return shapely.union_all(thin) if thin else Polygon()


def mouth_room(design: Design, outline: Polygon, channels: tuple[Channel, ...]) -> BaseGeometry:
    """The edge mouths, and half a tube's width round them: where no bridge goes."""
    mouths = edge_mouths(outline, channels)
    return shapely.union_all(mouths).buffer(design.ports.tube_od_mm / 2.0) if mouths else Polygon()


def barb_hole_layer(layer: str) -> str:
    """The laser layer (and file) of the barb holes cut in a pouch layer's outer ply."""
    return f"{layer}{BARB_HOLES}"


def barb_hole_layers(laminate: Laminate) -> list[tuple[int, str, str]]:
    """(stack position, pouch layer, its barb-hole layer) for every pouch layer with barb holes."""
    used = {p.layer for p in laminate.paths if p.kind == "barb"}
    return [(i, layer.name, barb_hole_layer(layer.name))
            for i, layer in enumerate(laminate.layers, start=1) if barb_hole_layer(layer.name) in used]


def _face(design: Design, layer: Layer) -> str:
    names = [layer.name for layer in design.layers]
    rigid = [layer.role for layer in design.layers].index("rigid")
    return "top" if names.index(layer.name) < rigid else "bottom"


def face_of_layer(design: Design, layer_name: str) -> str:
    """``top`` for layers above the rigid layer, ``bottom`` below, ``middle`` for the rigid layer."""
    layer = next(s for s in design.layers if s.name == layer_name)
    return "middle" if layer.role == "rigid" else _face(design, layer)


def _pads(layouts: dict[str, JointLayout]) -> dict[tuple[str, str], Polygon]:
    return {(name, face): pad for name, layout in layouts.items() for face, pad in layout.sensor_pads.items()}


def _ring(polygon: BaseGeometry) -> LinearRing:
    return rings(polygon)[0]


def _unique(paths: list[Path]) -> list[Path]:
    """Drop paths drawn twice on the same layer with the same process (same shape)."""
    seen: set = set()
    out = []
    for path in paths:
        shape = path.shape
        key_shape = (shape.centre, shape.radius_mm) if isinstance(shape, Circle) else shapely.normalize(shape).wkb
        key = (path.layer, path.process, key_shape)
        if key not in seen:
            seen.add(key)
            out.append(path)
    return out
