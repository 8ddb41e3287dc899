"""The test coupon (``cut/coupon.dxf``): small pieces a lab cuts from scraps of each material
before the part, to tune the kerf and weld settings the design assumes.

- a **kerf square** per material (the fixture plate's, each stack layer's), drawn at its nominal
  side with no kerf compensation: the side it comes out at gives the kerf;
- per pouch film, a block of the pressed two-ply sheet, cut free along its outline with the
  release's film cut (one pass, one sheet), holding
  - a **bond ladder**: rungs of two bond lines at decreasing centre-to-centre spacings, whose
    welds merge once the spacing is below the weld width;
  - a **channel ladder**: channels of increasing drawn width, each open at the block's top edge
    (the film cut opens them) and closed below, to see which widths open;
  - the film's own kerf square, cut and bonded as the pouch sheets are;
  - one **test pouch** of the design's first joint with its channel and an edge mouth for the
    design's tube (:mod:`laminate.port_shapes`), which the film cut opens: the tube goes in and
    the pouch is inflated.

The coupon's paths are :class:`laminate.geometry.Path` on a "layer" named by the material, so
each material's pieces can be cut from its own scrap (in ``coupon.dxf`` each is on DXF layer
``<material>_<process>``). Nothing is kerf-compensated: the pieces measure the kerf.
"""

from __future__ import annotations

from dataclasses import dataclass

import shapely
from shapely.geometry import LinearRing, LineString, Polygon

from laminate.channels import channel_polygon
from laminate.geometry import Path, rings
from laminate.linkage import Vec
from laminate.port_shapes import port_shape
from laminate.ports import FACES, Fan, PortSizes, port_sizes
from laminate.spec import Design

# A kerf square's nominal side, mm: long enough that calipers read it to 0.02 mm, small enough
# for a scrap.
KERF_SQUARE_MM = 20.0
# Centre-to-centre spacings of the bond ladder's rungs, mm: from well apart (2 mm) to well
# below any weld a film laser makes (0.3 mm).
BOND_SPACINGS_MM = (2.0, 1.6, 1.3, 1.0, 0.8, 0.6, 0.5, 0.4, 0.3)
RUNG_LENGTH_MM = 15.0
# Drawn widths of the channel ladder, mm (the design's own width is added).
CHANNEL_WIDTHS_MM = (0.6, 0.8, 1.0, 1.2, 1.5, 2.0)
CHANNEL_LENGTH_MM = 20.0
# Film round and between the coupon's pieces, mm (at least two of the design's bonds).
MARGIN_MM = 4.0
# Between neighbouring kerf-square blocks, mm.
BLOCK_GAP_MM = 5.0
# The test pouch's channel runs this far between the mouth's flare and the pouch, mm.
TEST_RUN_MM = 5.0


@dataclass(frozen=True)
class CouponBlock:
    """One piece (or group of pieces) of the coupon, cut from one material."""

    material: str
    what: str
    box: Polygon
    """where it lies on the coupon, mm"""


@dataclass(frozen=True)
class Coupon:
    paths: tuple[Path, ...]
    blocks: tuple[CouponBlock, ...]
    bond_rungs: tuple[tuple[float, Vec], ...]
    """(centre-to-centre spacing, the rung's lower left end), mm"""
    channel_rungs: tuple[tuple[float, Vec], ...]
    """(drawn width, the channel's open end on the block edge), mm"""
    test_pouch: Polygon | None
    """the test pouch's sealed region (pouch, channel, mouth), mm"""
    film_outline: Polygon | None
    """the film block's outline, along which the film cut opens the mouth and the channels, mm"""


def coupon_materials(design: Design) -> list[str]:
    """Every material the build cuts, once: the fixture plate's, then the stack's in order."""
    out = [design.fixtures.plate.material]
    for layer in design.layers:
        if layer.material not in out:
            out.append(layer.material)
    return out


def _pouch_materials(design: Design) -> set[str]:
    return {layer.material for layer in design.layers if layer.role == "pouch"}


def _square(x: float, y: float) -> Polygon:
    return shapely.box(x, y, x + KERF_SQUARE_MM, y + KERF_SQUARE_MM)


def _ring(polygon: Polygon) -> LinearRing:
    return rings(polygon)[0]


def build_coupon(design: Design) -> Coupon:
    """The coupon of ``design``: a film block per pouch material, then a kerf square for every
    other material, left to right."""
    paths: list[Path] = []
    blocks: list[CouponBlock] = []
    bond_rungs: list[tuple[float, Vec]] = []
    channel_rungs: list[tuple[float, Vec]] = []
    pouch = outline = None
    x = 0.0
    films = _pouch_materials(design)
    for material in coupon_materials(design):
        if material in films:
            film = _film_block(design, material, x)
            paths += film.paths
            blocks += film.blocks
            bond_rungs += film.bond_rungs
            channel_rungs += film.channel_rungs
            pouch, outline = pouch or film.test_pouch, outline or film.film_outline
            x = film.film_outline.bounds[2] + BLOCK_GAP_MM if film.film_outline is not None else x
            continue
        square = _square(x, 0.0)
        paths.append(Path(material, "cut", _ring(square), "kerf_square", material))
        blocks.append(CouponBlock(material, "kerf square", square))
        x += KERF_SQUARE_MM + BLOCK_GAP_MM
    return Coupon(tuple(paths), tuple(blocks), tuple(bond_rungs), tuple(channel_rungs), pouch, outline)


def _film_block(design: Design, material: str, x0: float) -> Coupon:
    """The block of pressed film: channel ladder and test pouch hanging from its top edge, bond
    ladder and kerf square below."""
    ch = design.channels
    margin = max(MARGIN_MM, 2.0 * ch.min_bond_mm)
    gap = max(2.0, 2.0 * ch.min_bond_mm)
    widths = sorted(set(CHANNEL_WIDTHS_MM) | {ch.width_mm})
    sizes = port_sizes(design, 1)
    spec = design.joints[0].pouch
    pouch_w = max(spec.width_mm, sizes.mouth_drawn)
    # along the top edge: the channels, then the test pouch
    top_x = [x0 + margin]
    for w in widths:
        top_x.append(top_x[-1] + w + gap)
    pouch_x = top_x[-1] + pouch_w / 2.0
    top_end = pouch_x + pouch_w / 2.0 + margin
    # along the bottom: the bond rungs, then the kerf square
    low_x = [x0 + margin]
    for s in BOND_SPACINGS_MM:
        low_x.append(low_x[-1] + s + gap)
    square_x = low_x[-1]
    low_end = square_x + KERF_SQUARE_MM + margin
    down = design.ports.mouth_depth_mm + sizes.flare + TEST_RUN_MM + spec.length_mm
    top_h = max(CHANNEL_LENGTH_MM, down)
    low_h = max(RUNG_LENGTH_MM, KERF_SQUARE_MM)
    height = margin + low_h + gap + top_h + margin
    box = shapely.box(x0, 0.0, max(top_end, low_end), height)
    paths = [Path(material, "film_cut", _ring(box), "coupon_outline", material)]
    past = design.ports.mouth_past_mm
    channel_rungs = []
    for left, w in zip(top_x, widths, strict=False):  # top_x ends with the test pouch's place
        slot = shapely.box(left, height - CHANNEL_LENGTH_MM, left + w, height + past)
        paths.append(Path(material, "bond", _ring(slot), "coupon_channel", f"{w:g}"))
        channel_rungs.append((w, (left + w / 2.0, height)))
    bond_rungs = []
    for left, s in zip(low_x, BOND_SPACINGS_MM, strict=False):  # low_x ends with the kerf square's place
        for at in (left, left + s):
            paths.append(Path(material, "bond", LineString([(at, margin), (at, margin + RUNG_LENGTH_MM)]), "coupon_bond",
                              f"{s:g}"))
        bond_rungs.append((s, (left, margin)))
    square = _square(square_x, margin)
    paths.append(Path(material, "cut_bond", _ring(square), "kerf_square", material))
    pouch = _test_pouch(design, sizes, pouch_x, height, x0)
    paths += [Path(material, "bond", r, "coupon_pouch", design.joints[0].name) for r in rings(pouch)]
    blocks = (CouponBlock(material, "film block: bond and channel ladders, kerf square, test pouch", box),)
    return Coupon(tuple(paths), blocks, tuple(bond_rungs), tuple(channel_rungs), pouch, box)


def _test_pouch(design: Design, sizes: PortSizes, centre_x: float, edge_y: float, x0: float) -> Polygon:
    """The first joint's pouch below the block's top edge, its channel up to a mouth there."""
    spec = design.joints[0].pouch
    name = "test"
    u = centre_x - x0
    fan = Fan(
        root=name, link="coupon", origin=(x0, edge_y), u=(1.0, 0.0), v=(0.0, -1.0), channels=(name,),
        turn_u={name: u}, lane_v={name: 0.0}, port_v={f: {name: 0.0} for f in FACES}, port_u={f: {name: u} for f in FACES},
        footprint=Polygon(), sizes=sizes, mouth_edge=LineString([(x0, edge_y), (x0 + 1e3, edge_y)]), mode="side",
    )
    mouth = port_shape(design, fan, name, "top", Polygon())
    top = edge_y - design.ports.mouth_depth_mm - sizes.flare - TEST_RUN_MM
    interior = shapely.box(centre_x - spec.width_mm / 2.0, top - spec.length_mm, centre_x + spec.width_mm / 2.0, top)
    line = LineString([(centre_x, edge_y + design.ports.mouth_past_mm), (centre_x, top - 1e-3)])
    region = shapely.union_all([interior, channel_polygon(line, design.channels.width_mm), mouth])
    assert isinstance(region, Polygon)
    return region
