"""The fabrication sheet's test-coupon section: what ``cut/coupon.dxf`` holds, how to cut it, how
to measure each piece and which YAML key each measurement sets (see :mod:`laminate.layout.coupon`)."""

from __future__ import annotations

from export.files import COUPON_FILE
from export.pens import LIGHTBURN_LAYER, PROCESS_PENS
from export.settings import RELEASE_PROCESSES, SettingRow, coupon_rows
from laminate.design.stack import CALIBRATE, PathProcess
from laminate.layout.coupon import (
    KERF_SQUARE_MM,
    RUNG_LENGTH_MM,
    TEST_JOINT_PREFIX,
    TEST_JOINTS,
    Coupon,
    CouponBlock,
    build_coupon,
    film_cut_stop_mm,
)
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate


def _pens(layer: str, processes: list[PathProcess]) -> str:
    return ", ".join(
        f"`{layer}_{p}` ({PROCESS_PENS[p].name}, LightBurn {LIGHTBURN_LAYER[PROCESS_PENS[p].name]})" for p in processes
    )


def _where(block: CouponBlock) -> str:
    x0, y0, x1, y1 = block.box.bounds
    return f"({x0:.1f}, {y0:.1f}) to ({x1:.1f}, {y1:.1f})"


def _film_rows(laminate: Laminate, coupon: Coupon, block: CouponBlock) -> list[str]:
    assert block.stock is not None
    stock = block.stock
    s, m = stock.layer, stock.material
    processes = list(dict.fromkeys(p.process for p in coupon.paths if p.layer == s))
    name = laminate.design.material_library[m].stock_name(stock.ply_mm, stock.plies)
    stop = film_cut_stop_mm(laminate.design, m)
    return [
        f"| film block (press two plies first) | {name} | {_where(block)} | {_pens(s, processes)} | — | — |",
        f"| its kerf square | {name} | lower right of the block | cut_bond | the square's side s: "
        f"kerf = {KERF_SQUARE_MM:g} − s; "
        f"the width of the weld along its edge, under a loupe | `materials.{m}.kerf_mm`; "
        f"`materials.{m}.laser.cut_bond.bond_width_mm` |",
        f"| bond ladder | {name} | lower left: rungs of two {RUNG_LENGTH_MM:g} mm bond lines "
        + ", ".join(dict.fromkeys(f"{s:g}" for s, _ in coupon.bond_rungs))
        + " mm apart | bond | the weld's width on the widest rung; the closest rung whose two welds still leave clear film "
        f"between them | `materials.{m}.laser.bond.bond_width_mm`; `materials.{m}.rules.min_bond_land_mm` |",
        f"| channel ladder | {name} | upper left: channels drawn "
        + ", ".join(dict.fromkeys(f"{w:g}" for w, _ in coupon.channel_rungs))
        + f" mm wide, running past the top edge | bond, film_cut | the film cut stops {stop:.2f} mm short of the "
        "channels, as the release stops short of the mouths (its melt would weld them shut): lay a steel rule along the "
        "top edge and cut the film between the cut's two ends with a scalpel, then blow into each open end (or push a "
        "0.3 mm wire in): the narrowest that opens over its whole length | `channels.width_mm` (at least that); "
        f"`materials.{m}.rules.min_channel_width_mm` |",
    ]


def _joint_rows(laminate: Laminate, coupon: Coupon, block: CouponBlock) -> list[str]:
    design = laminate.design
    ports = design.ports
    joint = coupon.test_joint
    release = [r for r in coupon_rows(laminate, coupon) if r.layer == TEST_JOINT_PREFIX + RELEASE_LAYER]
    passes = ", ".join(f"{r.process} {r.passes} pass{'' if r.passes == 1 else 'es'}" for r in release)
    pens = _pens(TEST_JOINT_PREFIX + RELEASE_LAYER, [p for p in RELEASE_PROCESSES if any(r.process == p for r in release)])
    first, second = (j.name for j in joint.linkage.joints[:2])
    n = len(joint.channels)
    opening = (
        f"cut each mouth's film tab with a scalpel flush with the FR4 edge (the release stops short of the mouths), "
        f"slide the {ports.tube} ({ports.tube_od_mm:g} mm OD) {ports.mouth_depth_mm:g} mm in between the plies and seal it"
        if ports.style == "edge" else f"push the {ports.tube} over each barb stem and seal it"
    )
    return [
        f"| test joint: its layers | every stock | {_where(block)} | `{TEST_JOINT_PREFIX}<layer>_<process>` | cut and "
        "stack it as the build's steps say, from the fixture to the stack on its pins, each "
        f"`{TEST_JOINT_PREFIX}<layer>` in place of that layer's file and `{TEST_JOINT_PREFIX}fixture` in place of the "
        "fixture (a plate scrap taped to the bed, the coupon placed the same way for every job) | — |",
        f"| test joint: release through the moat | the bonded stack, {sum(x.total_thickness_mm for x in design.layers):.3f} "
        f"mm | its frame | {pens} | run as the build's release ({passes}): the film cut must go through both sheets across "
        "the empty moat, the bottom one after the top, and leave the bottom ply free of the backing; the bridge cut "
        "through every bridge; the part lifts out with no film across the moat | `fixtures.release.film`, "
        "`fixtures.release.bridge` (their passes) |",
        f"| test joint: mouths and pouches | its {n} ports | its base edge | — | {opening}; inflate each pouch through "
        "its tube (flow check): each must fill and hold | `ports.mouth_margin_mm` if a tube is tight; "
        "`fixtures.release.film` if a cut welds a mouth or leaves the plies joined |",
        f"| test joint: channel across a bending gap | {second}'s channels | across {first}'s gap | — | bend {first} to "
        f"its stop and back 20 times, then hold it bent and inflate {second}'s pouches through their tubes: each must "
        f"fill and empty as freely as with {first} flat (flow check) | `channels.width_mm`, `channels.min_bond_mm` |",
    ]


def _derived_notes(rows: list[SettingRow]) -> list[str]:
    """The settings the coupon checks that were derived for a thickness (not measured)."""
    derived = [r for r in rows if r.source.endswith(CALIBRATE)]
    if not derived:
        return []
    lines = ["", "Settings derived for a thickness Table 1 does not give (calibrate them on these pieces first, then set "
                 "each in `materials.<material>.laser.<process>` with `thickness_mm`, the stock's thickness):", ""]
    seen: set[tuple[str, str]] = set()
    for r in derived:
        if (r.material, r.process) not in seen:
            seen.add((r.material, r.process))
            lines.append(f"- `{r.layer}_{r.process}`: {r.power_pct:g} % / {r.speed_pct:g} % / {r.ppi} PPI, {r.passes} "
                         f"pass{'' if r.passes == 1 else 'es'}: {r.source}")
    return lines


def coupon_section(laminate: Laminate, coupon: Coupon | None = None) -> list[str]:
    """The fabrication sheet's section on the test coupon (``coupon``: the design's, if already built)."""
    design = laminate.design
    coupon = coupon or build_coupon(design)
    lines = [
        "## Test coupon (after the fixture, before the part's sheets)",
        "",
        f"`cut/{COUPON_FILE}` tunes the kerf, weld and thickness settings on scraps before the part is cut. Each stock's "
        "pieces are on their own DXF layers `<stock>_<process>`; cut one stock at a time: lay a scrap of it under its "
        "pieces (the plate's stock on the bed itself, every other stock on paper on the fixture plate), select only those "
        "pieces and cut the selection (LightBurn: *Cut Selected Graphics*; ULS: print the selection), with that stock's "
        f"rows of `cut/cut_settings.csv` (file `coupon.dxf`; its `focus_height_mm` is the thickness to enter). These pieces are "
        "not kerf-compensated and register with nothing. After measuring, set the keys below in the design and rebuild; "
        f"then cut the test joint ({TEST_JOINTS} joints of joint {design.joints[0].name!r}'s pouch in the design's stack, "
        "kerf-compensated and registered like the part) from the rebuilt coupon: it runs the build's own process in small.",
        "",
        "| piece | stock | where (mm) | pens | measure | then set |",
        "|---|---|---|---|---|---|",
    ]
    for block in coupon.blocks:
        if block.stock is None:
            lines += _joint_rows(laminate, coupon, block)
            continue
        stock = block.stock
        if block.what == "kerf square":
            name = design.material_library[stock.material].stock_name(stock.ply_mm, stock.plies)
            processes = list(dict.fromkeys(p.process for p in coupon.paths if p.layer == stock.layer))
            lines.append(
                f"| kerf square | {name} | {_where(block)} | {_pens(stock.layer, processes)} | the square's side s with "
                f"calipers: kerf = {KERF_SQUARE_MM:g} − s; the cut must go through | `materials.{stock.material}.kerf_mm` |"
            )
            continue
        lines += _film_rows(laminate, coupon, block)
    return lines + _derived_notes(coupon_rows(laminate, coupon)) + [""]
