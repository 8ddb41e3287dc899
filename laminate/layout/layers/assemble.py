"""The last stage: every layer's paths from the routed channels (:func:`build_layers`), as a
:class:`~laminate.layout.layers.paths.Laminate`, with the bridges (:mod:`laminate.layout.layers.bridges`),
seals (:mod:`~laminate.layout.layers.seals`), release and fixture plate of this stage's other modules.

Per layer role (see docs/model.md §1):

- rigid (FR4): the sheet outline and alignment holes are cut; the links are freed from the frame
  by a moat cut all round the part, interrupted by bridges, and from each other by the gaps;
  sensor placement is marked, with a triangle at the pad's parent-side edge where the leads leave
  it (:func:`lead_mark`).
- adhesive: everything the rigid layer keeps, less every pouch's inflating region, so the pouch
  ends and the sensor pads are bonded to the links and no pouch is glued shut, and less every
  port's tube zone (a mouth's insertion depth by its width and welds, a barb pad and its weld:
  :func:`laminate.layout.routes.port_shapes.tube_zone`), so both plies are free round each tube; the bottom
  adhesive also less the bottom sensor windows (:func:`bottom_windows`), so no bare adhesive
  faces the plate.
- pouch (two TPU plies): the sheet outline, alignment holes and a window over each sensor pad are
  cut and bonded; each pouch's interior with its channel and port pad is bounded by a bond line.
- release: the part outline through the films of the bonded stack once it is assembled, and the
  whole stack across each bridge (:mod:`laminate.layout.layers.release`).
- fixture: the plate left on the laser bed, with the pin holes and the sheet outline
  (:mod:`laminate.layout.layers.registration`).

Kerf compensation: the laser burns half its kerf either side of a path, so every cut path of a
layer is offset by half that layer's material kerf to make parts come out at nominal size:
removed regions (moat, gaps, windows, adhesive cut-outs) shrink, the sheet outline grows and
hole circles shrink; bond and mark paths are not offset (they cut nothing away). The release
film cut grows the outline by half the films' kerf, its bridge cuts by half the rigid layer's
(see :mod:`laminate.layout.layers.release`). A kerf of 0 gives exactly the uncompensated paths. ``material``
and ``removed`` stay nominal.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import shapely
from shapely.geometry import LinearRing, Polygon
from shapely.geometry.base import BaseGeometry

from laminate.design.release_settings import FILM_CUT, release_kerfs_mm
from laminate.design.spec import Design
from laminate.design.stack import Layer, PathProcess
from laminate.layout.base.joint_sizes import WINDOW_CLEARANCE_MM
from laminate.layout.base.shapes import polygons, rings
from laminate.layout.lanes.joint_layout import JointLayout
from laminate.layout.layers.bridges import moat_outer, place_bridges
from laminate.layout.layers.kerf import MITRE_LIMIT, grow_kept, hole_radius, shrink_removed
from laminate.layout.layers.paths import RELEASE_LAYER, Circle, Laminate, Path, barb_hole_layer, face_of
from laminate.layout.layers.registration import FIXTURE_LAYER, fixture_kerf_mm, fixture_paths
from laminate.layout.layers.release import release_paths
from laminate.layout.layers.seals import second_seal_lines
from laminate.layout.linkage.links import FlatLinkage
from laminate.layout.routes.channels import Channel, Routes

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


def build_layers(routes: Routes) -> Laminate:
    """Every layer's paths from the routed channels: the stack's layers in order, then the
    release cut and the fixture plate."""
    plan = routes.plan
    design, linkage, layouts, channels = plan.design, plan.linkage, plan.layouts, routes.channels
    sheet = _sheet(design, linkage)
    holes = alignment_holes(design, sheet)
    bridges = place_bridges(design, linkage, mouth_room(design, linkage.outline, channels))
    cuts = _Cuts.of(design, linkage, layouts, channels, bridges)
    paths: list[Path] = []
    material: dict[str, BaseGeometry] = {}
    removed: dict[str, BaseGeometry] = {}
    kerfs: dict[str, float] = {}
    for layer in design.layers:
        kerf = kerfs[layer.name] = design.material_of(layer).kerf_mm
        cut: PathProcess = "cut_bond" if layer.role == "pouch" else "cut"
        paths.append(Path(layer.name, cut, _ring(grow_kept(sheet, kerf)), "sheet"))
        paths += [Path(layer.name, cut, Circle(h.centre, hole_radius(h.radius_mm, kerf)), "hole") for h in holes]
        if layer.role == "pouch":
            made = _pouch_paths(design, layer, layouts, channels, sheet, cuts)
            kerfs.update({p.layer: kerf for p in made.paths if p.kind == "barb"})
        elif layer.role == "adhesive":
            made = _adhesive_paths(design, layer, layouts, cuts)
        else:
            made = _rigid_paths(design, layer, layouts, cuts)
        paths += made.paths
        removed[layer.name], material[layer.name] = made.removed, made.material
    kerfs[RELEASE_LAYER] = release_kerfs_mm(design)[FILM_CUT]
    mouths = edge_mouths(linkage.outline, channels)  # the film cut stops short of each
    paths += [Path(RELEASE_LAYER, process, shape, kind)
              for process, shape, kind in release_paths(design, linkage.outline, bridges, mouths)]
    kerfs[FIXTURE_LAYER] = fixture_kerf_mm(design)
    stems = tuple(Circle(c.port_centre, design.ports.barb_od_mm / 2.0) for c in channels
                  if c.hole is not None and c.face == "bottom")
    paths += [Path(FIXTURE_LAYER, process, shape, kind)
              for process, shape, kind in fixture_paths(design, sheet, holes, stems)]
    return Laminate(design=design, linkage=linkage, layouts=layouts, channels=channels, sheet=sheet, holes=holes,
                    bridges=bridges, paths=tuple(_unique(paths)), material=material, removed=removed, kerf_mm=kerfs)


@dataclass(frozen=True)
class _Cuts:
    """The regions every layer's cuts are made from, computed once for the stack."""

    outline: Polygon
    links: BaseGeometry
    """the link pieces' union: the rigid layer's material"""
    rigid_removed: BaseGeometry
    """the moat (less the bridges) and the bending gaps"""
    interiors: BaseGeometry
    """every pouch's inflating region"""
    zones: BaseGeometry
    """every port's tube zone and the slivers it leaves (:func:`_tube_zones`)"""

    @classmethod
    def of(cls, design: Design, linkage: FlatLinkage, layouts: dict[str, JointLayout], channels: tuple[Channel, ...],
           bridges: tuple[Polygon, ...]) -> _Cuts:
        outline = linkage.outline
        moat = moat_outer(design, outline)
        gaps = shapely.union_all([joint.gap for joint in linkage.joints]).intersection(moat)
        links = shapely.union_all([link.polygon for link in linkage.links])
        interiors = shapely.union_all([layout.pouch_interior for layout in layouts.values()])
        zones = _tube_zones(design, channels, moat, links.difference(interiors))
        rigid_removed = shapely.union_all([moat.difference(outline).difference(shapely.union_all(bridges)), gaps])
        return cls(outline, links, rigid_removed, interiors, zones)

    @cached_property
    def adhesive_cut(self) -> BaseGeometry:
        """What every adhesive layer cuts away: the rigid layer's cuts, the pouch interiors, the tube zones."""
        return shapely.union_all([self.rigid_removed, self.interiors, self.zones])

    @cached_property
    def adhesive_kept(self) -> BaseGeometry:
        return self.links.difference(shapely.union_all([self.interiors, self.zones]))


@dataclass(frozen=True)
class _LayerCut:
    """One stack layer's paths (after its sheet and holes), what it removes and what it keeps."""

    paths: list[Path]
    removed: BaseGeometry
    material: BaseGeometry


def _pouch_paths(design: Design, layer: Layer, layouts: dict[str, JointLayout], channels: tuple[Channel, ...],
                 sheet: Polygon, cuts: _Cuts) -> _LayerCut:
    """A pouch layer's windows, bonds, seals, labels and barb holes; and what it removes (the windows)."""
    name = layer.name
    kerf = design.material_of(layer).kerf_mm
    face = face_of(design, layer)
    face_windows = {joint: pad.buffer(WINDOW_CLEARANCE_MM, join_style="mitre")
                    for (joint, pad_face), pad in sorted(_pads(layouts).items()) if pad_face == face}
    paths = [Path(name, "cut_bond", r, "window", joint)
             for joint, window in face_windows.items() for r in rings(shrink_removed(window, kerf))]
    mine = tuple(c for c in channels if c.face == face)
    for channel in mine:
        region = shapely.union_all([layouts[channel.joint].pouch_bonds[face], channel.polygon, channel.port])
        paths += [Path(name, "bond", r, "pouch", channel.joint) for r in rings(region)]
    paths += [Path(name, "bond", line, "seal", joint) for joint, line in second_seal_lines(layouts, mine)]
    if "mark" in design.material_of(layer).laser:  # a material that cannot be marked gets no labels
        paths += [Path(name, "mark", r, "label", c.joint) for c in mine if c.label is not None for r in rings(c.label)]
    barbs = [c for c in mine if c.hole is not None]
    if barbs:  # cut in the outer ply alone, before the plies are pressed, to the sheet's size
        holes_layer = barb_hole_layer(name)
        radius = hole_radius(design.ports.barb_od_mm / 2.0, kerf)
        paths += [Path(holes_layer, "cut", Circle(c.port_centre, radius), "barb", c.joint) for c in barbs]
        paths.append(Path(holes_layer, "cut", _ring(grow_kept(sheet, kerf)), "sheet"))
    removed = shapely.union_all(list(face_windows.values()))
    return _LayerCut(paths, removed, cuts.outline.difference(removed))


def _adhesive_paths(design: Design, layer: Layer, layouts: dict[str, JointLayout], cuts: _Cuts) -> _LayerCut:
    """An adhesive layer's cut-outs (the bottom one's also under the sensor windows)."""
    cut_out, kept = cuts.adhesive_cut, cuts.adhesive_kept
    windows = bottom_windows(layouts) if face_of(design, layer) == "bottom" else Polygon()
    if not windows.is_empty:  # nothing sticky faces the plate while the stack is built and released
        cut_out, kept = cut_out.union(windows), kept.difference(windows)
    kerf = design.material_of(layer).kerf_mm
    return _LayerCut([Path(layer.name, "cut", r, "adhesive") for r in rings(shrink_removed(cut_out, kerf))], cut_out, kept)


def _rigid_paths(design: Design, layer: Layer, layouts: dict[str, JointLayout], cuts: _Cuts) -> _LayerCut:
    """The rigid layer's moat and gaps, its sensor marks and lead marks."""
    kerf = design.material_of(layer).kerf_mm
    paths = [Path(layer.name, "cut", r, "moat") for r in rings(shrink_removed(cuts.rigid_removed, kerf))]
    # both faces' pads share one plan; the duplicate mark is dropped by _unique
    for (joint, _), pad in sorted(_pads(layouts).items()):
        paths.append(Path(layer.name, "mark", _ring(pad), "sensor", joint))
        paths.append(Path(layer.name, "mark", _ring(lead_mark(layouts[joint], pad)), "leads", joint))
    return _LayerCut(paths, cuts.rigid_removed, cuts.links)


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
