"""The fabrication sheet's test-coupon section: what ``cut/coupon.dxf`` holds, how to cut it, how
to measure each piece and which YAML key each measurement sets (see :mod:`laminate.coupon`)."""

from __future__ import annotations

from export.files import COUPON_FILE
from export.pens import LIGHTBURN_LAYER, PROCESS_PENS
from laminate.coupon import KERF_SQUARE_MM, RUNG_LENGTH_MM, build_coupon
from laminate.geometry import Laminate
from laminate.stack import PathProcess


def _pens(material: str, processes: list[PathProcess]) -> str:
    return ", ".join(
        f"`{material}_{p}` ({PROCESS_PENS[p].name}, LightBurn {LIGHTBURN_LAYER[PROCESS_PENS[p].name]})" for p in processes
    )


def coupon_section(laminate: Laminate) -> list[str]:
    design = laminate.design
    coupon = build_coupon(design)
    ports = design.ports
    lines = [
        "## Test coupon (before the first job)",
        "",
        f"`cut/{COUPON_FILE}` tunes the kerf and weld settings on scraps before the part is cut. Each material's pieces "
        "are on their own DXF layers `<material>_<process>`; cut one material at a time: lay a scrap of it on the bed "
        "under its pieces, select only those pieces and cut the selection (LightBurn: *Cut Selected Graphics*; ULS: "
        "print the selection), with that material's rows of `cut/cut_settings.csv` (file `coupon.dxf`). The coupon is "
        "not kerf-compensated and registers with nothing. After measuring, set the keys below in the design and rebuild.",
        "",
        "| piece | material | where (mm) | pens | measure | then set |",
        "|---|---|---|---|---|---|",
    ]
    for block in coupon.blocks:
        x0, y0, x1, y1 = block.box.bounds
        where = f"({x0:.1f}, {y0:.1f}) to ({x1:.1f}, {y1:.1f})"
        processes = list(dict.fromkeys(p.process for p in coupon.paths if p.layer == block.material))
        if block.what == "kerf square":
            lines.append(
                f"| kerf square | {block.material} | {where} | {_pens(block.material, processes)} | the square's side s with "
                f"calipers: kerf = {KERF_SQUARE_MM:g} − s | `materials.{block.material}.kerf_mm` |"
            )
            continue
        m = block.material
        lines += [
            f"| film block (press two plies first) | {m} | {where} | {_pens(m, processes)} | — | — |",
            f"| its kerf square | {m} | lower right of the block | cut_bond | the square's side s: "
            f"kerf = {KERF_SQUARE_MM:g} − s; "
            f"the width of the weld along its edge, under a loupe | `materials.{m}.kerf_mm`; "
            f"`materials.{m}.laser.cut_bond.bond_width_mm` |",
            f"| bond ladder | {m} | lower left: rungs of two {RUNG_LENGTH_MM:g} mm bond lines "
            + ", ".join(f"{s:g}" for s, _ in coupon.bond_rungs)
            + f" mm apart | bond | the weld's width on the widest rung; the closest rung whose two welds still leave clear film "
            f"between them | `materials.{m}.laser.bond.bond_width_mm`; `materials.{m}.rules.min_bond_land_mm` |",
            f"| channel ladder | {m} | upper left: channels drawn "
            + ", ".join(f"{w:g}" for w, _ in coupon.channel_rungs)
            + f" mm wide, open at the top edge | bond, film_cut | blow into each open end (or push a 0.3 mm wire in): the "
            f"narrowest that opens over its whole length | `channels.width_mm` (at least that); "
            f"`materials.{m}.rules.min_channel_width_mm` |",
            f"| test pouch | {m} | upper right: joint {design.joints[0].name!r}'s pouch, its channel and an edge mouth | bond, "
            f"film_cut | the film cut must open the mouth: slide the {ports.tube} ({ports.tube_od_mm:g} mm OD) "
            f"{ports.mouth_depth_mm:g} mm in between the plies, seal it and inflate; the pouch must hold | "
            "`ports.mouth_margin_mm` if the tube is tight; `fixtures.release.film` if the cut welds the mouth shut or "
            "leaves the plies joined |",
        ]
    return lines + [""]
