"""The test coupon (``cut/coupon.dxf``): small pieces a lab cuts from scraps of each stock before
the part, to tune the kerf, weld and thickness-derived settings the design assumes.

- a **kerf square** per stock (the fixture plate's, each stack layer's material at each of its
  thicknesses), drawn at its nominal side with no kerf compensation: the side it comes out at
  gives the kerf, and whether its (perhaps thickness-derived) setting cut it through;
- per pouch stock, a block of the pressed two-ply sheet, cut free along its outline with the
  release's film cut (one pass, one sheet), holding
  - a **bond ladder**: rungs of two bond lines at decreasing centre-to-centre spacings, whose
    welds merge once the spacing is below the weld width;
  - a **channel ladder**: channels of increasing drawn width, each running past the block's top
    edge and closed below. The film cut stops short of them (it would weld them shut, as it would
    a mouth): the scalpel opens them along the top edge, as it opens the part's mouths;
  - the film's own kerf square, cut and bonded as the pouch sheets are;
- the **test joint** (:func:`coupon_joint_design`): two joints of the design's first pouch on a
  short chain in the design's own stack, laid out by the same code as the part and drawn exactly
  as the part's files draw theirs (kerf-compensated, with its alignment holes and its own small
  fixture plate). It is the real process in small: the layers pressed on the pins, the **release
  through the moat** (the films cut through the empty moat, the bottom sheet after the top, with
  the release's real passes, and the bridge cut), each **mouth opened** as the part's are, and a
  **channel across a bending gap** (joint 2's channel crosses joint 1's gap) that must still carry
  air with joint 1 bent.

The coupon's paths are :class:`laminate.layout.layers.paths.Path` on a "layer" named by the stock (the
material, with its thickness when one material comes in two) or ``joint_<layer>`` for the test
joint, so each stock's pieces are cut from its own scrap (in ``coupon.dxf`` each is on DXF layer
``<layer>_<process>``). Only the test joint is kerf-compensated: the other pieces measure the kerf.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import shapely
from shapely import affinity
from shapely.geometry import LinearRing, LineString, Polygon

from laminate.design.errors import DesignError
from laminate.design.spec import Design, design_from_data
from laminate.layout.base.frames import Vec
from laminate.layout.base.port_sizes import port_sizes
from laminate.layout.base.shapes import rings
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import Circle, Laminate, Path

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
# Between neighbouring blocks, mm.
BLOCK_GAP_MM = 5.0
# The test joint: two joints, so the second's channel crosses the first's gap.
TEST_JOINTS = 2
TEST_JOINT_PREFIX = "joint_"
"""the coupon layers of the test joint's pieces are this plus the part's layer name"""
# Room round the test joint's pouches and ports, mm: the base's edge holds a mouth per pouch and
# face (two pitches a pouch) and the labels; a link holds a pouch half of each joint it meets.
# Room left beside the test joint's port row and pouches, mm: tried in turn, the least that lays
# out is used (the port fan's depth across the base grows with the tube and the mouths' margins,
# which no closed formula here follows).
TEST_EDGE_SPARES_MM = (2.0, 4.0, 8.0, 16.0)
TEST_LINK_SPARE_MM = 3.0


@dataclass(frozen=True)
class Stock:
    """One sheet the coupon is cut from: a material at one thickness."""

    layer: str
    """the coupon layer of its pieces: the material, or ``<material>_<thickness>mm`` when the
    design uses the material at two thicknesses"""
    material: str
    ply_mm: float
    plies: int = 1

    @property
    def thickness_mm(self) -> float:
        return self.ply_mm * self.plies


@dataclass(frozen=True)
class CouponBlock:
    """One piece (or group of pieces) of the coupon, cut from one stock."""

    stock: Stock | None
    """None: the test joint, cut from every stock"""
    what: str
    box: Polygon
    """where it lies on the coupon, mm"""


@dataclass(frozen=True)
class Coupon:
    paths: tuple[Path, ...]
    blocks: tuple[CouponBlock, ...]
    stocks: tuple[Stock, ...]
    bond_rungs: tuple[tuple[float, Vec], ...]
    """(centre-to-centre spacing, the rung's lower left end), mm"""
    channel_rungs: tuple[tuple[float, Vec], ...]
    """(drawn width, the channel's open end on the block edge), mm"""
    test_joint: Laminate
    """the test joint as the part's files would draw it, before it is moved onto the coupon"""
    joint_offset: Vec
    """where the test joint's origin lies on the coupon, mm"""


def coupon_stocks(design: Design) -> list[Stock]:
    """Every stock the build cuts, once: the fixture plate's, then the stack's in order."""
    plate = design.fixtures.plate
    found = [(plate.material, plate.thickness_mm, 1)]
    for layer in design.layers:
        if (layer.material, layer.thickness_mm, layer.plies) not in found:
            found.append((layer.material, layer.thickness_mm, layer.plies))
    materials = [m for m, _, _ in found]
    return [Stock(m if materials.count(m) == 1 else f"{m}_{t:g}mm", m, t, n) for m, t, n in found]


def _square(x: float, y: float) -> Polygon:
    return shapely.box(x, y, x + KERF_SQUARE_MM, y + KERF_SQUARE_MM)


def _ring(polygon: Polygon) -> LinearRing:
    return rings(polygon)[0]


def build_coupon(design: Design) -> Coupon:
    """The coupon of ``design``: a film block per pouch stock, then a kerf square for every other
    stock, left to right, and the test joint above them."""
    paths: list[Path] = []
    blocks: list[CouponBlock] = []
    bond_rungs: list[tuple[float, Vec]] = []
    channel_rungs: list[tuple[float, Vec]] = []
    x = top = 0.0
    pouches = {(layer.material, layer.thickness_mm, layer.plies) for layer in design.layers if layer.role == "pouch"}
    stocks = coupon_stocks(design)
    for stock in stocks:
        if (stock.material, stock.ply_mm, stock.plies) in pouches:
            film = _film_block(design, stock, x)
            paths += film.paths
            blocks.append(film.block)
            bond_rungs += film.bond_rungs
            channel_rungs += film.channel_rungs
            box = film.block.box
        else:
            box = _square(x, 0.0)
            paths.append(Path(stock.layer, "cut", _ring(box), "kerf_square", stock.material))
            blocks.append(CouponBlock(stock, "kerf square", box))
        x, top = box.bounds[2] + BLOCK_GAP_MM, max(top, box.bounds[3])
    joint = coupon_joint_laminate(design)
    minx, miny, _, _ = joint.sheet.bounds
    offset = (-minx, top + BLOCK_GAP_MM - miny)
    paths += [_moved(p, offset) for p in joint.paths]
    blocks.append(CouponBlock(None, "test joint", affinity.translate(joint.sheet, *offset)))
    return Coupon(tuple(paths), tuple(blocks), tuple(stocks), tuple(bond_rungs), tuple(channel_rungs), joint, offset)


def _moved(path: Path, offset: Vec) -> Path:
    """A test-joint path on its coupon layer, moved onto the coupon."""
    dx, dy = offset
    shape = path.shape
    if isinstance(shape, Circle):
        moved: LinearRing | LineString | Circle = Circle((shape.centre[0] + dx, shape.centre[1] + dy), shape.radius_mm)
    else:
        moved = affinity.translate(shape, dx, dy)
    return replace(path, layer=TEST_JOINT_PREFIX + path.layer, shape=moved)


@dataclass(frozen=True)
class _FilmBlock:
    paths: tuple[Path, ...]
    block: CouponBlock
    bond_rungs: tuple[tuple[float, Vec], ...]
    channel_rungs: tuple[tuple[float, Vec], ...]


def _film_block(design: Design, stock: Stock, x0: float) -> _FilmBlock:
    """The block of pressed film: the channel ladder hanging from its top edge, the bond ladder
    and the kerf square below, the film cut round it stopping short of the channels."""
    ch = design.channels
    name = stock.layer
    margin = max(MARGIN_MM, 2.0 * ch.min_bond_mm)
    gap = max(2.0, 2.0 * ch.min_bond_mm)
    widths = sorted(set(CHANNEL_WIDTHS_MM) | {ch.width_mm})
    top_x = [x0 + margin]
    for w in widths:
        top_x.append(top_x[-1] + w + gap)
    low_x = [x0 + margin]
    for s in BOND_SPACINGS_MM:
        low_x.append(low_x[-1] + s + gap)
    square_x = low_x[-1]
    low_h = max(RUNG_LENGTH_MM, KERF_SQUARE_MM)
    height = margin + low_h + gap + CHANNEL_LENGTH_MM + margin
    x1 = max(top_x[-1] - gap + margin, square_x + KERF_SQUARE_MM + margin)
    paths = []
    past = design.ports.mouth_past_mm
    channel_rungs = []
    for left, w in zip(top_x, widths, strict=False):  # top_x ends past the last channel
        slot = shapely.box(left, height - CHANNEL_LENGTH_MM, left + w, height + past)
        paths.append(Path(name, "bond", _ring(slot), "coupon_channel", f"{w:g}"))
        channel_rungs.append((w, (left + w / 2.0, height)))
    bond_rungs = []
    for left, s in zip(low_x, BOND_SPACINGS_MM, strict=False):  # low_x ends with the kerf square's place
        for at in (left, left + s):
            paths.append(Path(name, "bond", LineString([(at, margin), (at, margin + RUNG_LENGTH_MM)]), "coupon_bond", f"{s:g}"))
        bond_rungs.append((s, (left, margin)))
    paths.append(Path(name, "cut_bond", _ring(_square(square_x, margin)), "kerf_square", stock.material))
    stop = film_cut_stop_mm(design, stock.material)
    opening = (top_x[0] - stop, top_x[-1] - gap + stop)
    film_cut = LineString([(opening[1], height), (x1, height), (x1, 0.0), (x0, 0.0), (x0, height), (opening[0], height)])
    paths.insert(0, Path(name, "film_cut", film_cut, "coupon_outline", stock.material))
    block = CouponBlock(stock, "film block: bond and channel ladders, kerf square", shapely.box(x0, 0.0, x1, height))
    return _FilmBlock(tuple(paths), block, tuple(bond_rungs), tuple(channel_rungs))


def film_cut_stop_mm(design: Design, material: str) -> float:
    """How far the film block's film cut stops short of a channel's drawn wall, mm: half the
    wall's weld, the clear film the design rules keep between a weld and the release melt, and
    half the film cut's own melt (the pouch cut-and-bond's weld)."""
    film = design.material_library[material]
    return film.weld_width_mm("bond") / 2.0 + film.rules.release_clearance_mm + film.weld_width_mm("cut_bond") / 2.0


def coupon_joint_design(design: Design, spare_mm: float = TEST_EDGE_SPARES_MM[0]) -> Design:
    """The coupon's test joint: a chain of :data:`TEST_JOINTS` joints of the design's first pouch
    and gap, in the design's stack, materials, fixtures, ports and channels, without sensors.
    Raises :class:`DesignError` if the test joint cannot be laid out."""
    first = design.joints[0]
    pouch, ch = first.pouch, design.channels
    sizes = port_sizes(design, TEST_JOINTS)
    run = ch.width_mm + 2.0 * ch.min_bond_mm  # a channel passing a pouch, with a bond each side
    base_mm = 2.0 * TEST_JOINTS * sizes.pitch + sizes.face_shift_u + sizes.label + spare_mm
    width_mm = pouch.width_mm + 2.0 * pouch.seal_margin_mm + TEST_JOINTS * run + spare_mm
    link_mm = pouch.length_mm + 2.0 * pouch.seal_margin_mm + TEST_LINK_SPARE_MM
    joint: dict[str, Any] = {"gap_mm": first.gap_mm, "pouch": pouch.model_dump()}
    data = {
        "name": f"{design.name}_test_joint",
        "description": f"test coupon: {TEST_JOINTS} joints of joint {first.name!r}'s pouch",
        "stack": {"layers": [layer.model_dump() for layer in design.layers]},
        "materials": {key: patch.model_dump(exclude_none=True) for key, patch in design.materials.items()},
        "fixtures": design.fixtures.model_dump(exclude_none=True),
        "ports": design.ports.model_dump(exclude={"link", "side_at_mm"}, exclude_none=True),
        "channels": ch.model_dump(),
        "sensor": {"faces": []},
        "linkage": {"chain": {
            "base": {"name": "base", "length_mm": round(base_mm, 6), "width_mm": round(width_mm, 6)},
            "links": [{"name": f"link{i}", "length_mm": round(link_mm, 6), "joint": {"name": f"j{i}", **joint}}
                      for i in range(1, TEST_JOINTS + 1)],
        }},
    }
    return design_from_data(data, f"{design.source_file} (test coupon)")


def coupon_joint_laminate(design: Design) -> Laminate:
    """The test joint's laminate (:func:`coupon_joint_design`), or a DesignError on ``design``
    saying the coupon's test joint cannot be laid out, and why."""
    reason = ""
    for spare_mm in TEST_EDGE_SPARES_MM:
        try:
            return build_laminate(coupon_joint_design(design, spare_mm))
        except DesignError as err:
            reason = "; ".join(p.message for p in err.problems)
    raise design.error(f"the test coupon's joint ({TEST_JOINTS} joints of the first joint's pouch) cannot be laid "
                       f"out: {reason}", design.joint_field(design.joints[0].name)) from None
