"""Laser settings sheets: ``cut/cut_settings.csv`` and ``cut/cut_settings.json``.

One row per file and process it fires: the pen (colour name, RGB, ACI) the paths are drawn with,
the power, speed, PPI and passes to give that pen in the laser driver, the focus height (the
material's top above the laser bed: plate, backing and material, :mod:`export.bed`), the kerf the paths are
compensated for, the weld width the design rules assumed (bond processes and the release film
cut), and where the values come from. The registration layer never fires and has no row. The
test coupon's rows come last, one per stock and process, then its test joint's (see
:mod:`laminate.layout.coupon`). Every setting is its material's at the thickness of the layer it cuts
(:func:`laminate.design.stack.at_thickness`).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from export.bed import bed_of, coupon_bed
from export.files import COUPON_FILE, cut_files
from export.pens import PROCESS_ORDER, PROCESS_PENS
from laminate.design.provenance import stamp
from laminate.design.release_settings import BRIDGE_CUT, FILM_CUT, release_settings, release_weld_width_mm
from laminate.design.spec import Design
from laminate.design.stack import (
    BOND_PROCESSES,
    LaserSetting,
    PathProcess,
    Process,
    ReleaseProcess,
    at_thickness,
    film_cut_setting,
)
from laminate.design.yamlio import FieldPath
from laminate.layout.base.port_sizes import barb_hole_setting
from laminate.layout.coupon import TEST_JOINT_PREFIX, Coupon, build_coupon
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate, barb_hole_layers
from laminate.layout.layers.registration import FIXTURE_LAYER


@dataclass(frozen=True)
class SettingRow:
    file: str
    layer: str
    material: str
    process: str
    colour: str
    rgb: str
    aci: int
    power_pct: float
    speed_pct: float
    ppi: int
    passes: int
    focus_height_mm: float | None
    """the material's top above the laser bed, the thickness to enter, mm (None: a coupon material no layer is made of)"""
    kerf_mm: float
    bond_width_mm: float | None
    """width of the weld the design rules assumed for this process, mm (None: not a weld)"""
    source: str


RELEASE_PROCESSES: tuple[ReleaseProcess, ...] = (FILM_CUT, BRIDGE_CUT)
"""the release layer's processes, in PROCESS_ORDER's order"""


def _used(laminate: Laminate, layer: str) -> list[PathProcess]:
    used = {p.process for p in laminate.paths_of(layer)}
    return [process for process in PROCESS_ORDER if process in used]


def _material_rows(laminate: Laminate, file: str, layer: str, key: str, thickness_mm: float,
                   where: FieldPath) -> list[SettingRow]:
    rows = []
    material = laminate.design.material_library[key]
    focus = bed_of(laminate, layer).focus_height_mm
    for process in _used(laminate, layer):
        setting = material.setting_for(process, thickness_mm)  # type: ignore[arg-type]  # a release process is not a key: None
        if setting is None:
            raise laminate.design.error(
                f"layer {layer!r} needs a {process!r} laser setting but material {key!r} has none", where,
            )
        weld = material.weld_width_mm(process) if process in BOND_PROCESSES else None
        rows.append(_row(file, layer, key, process, setting, laminate.kerf_mm[layer], weld, focus))
    return rows


def setting_rows(laminate: Laminate, coupon: Coupon | None = None) -> list[SettingRow]:
    """Every (file, process) the build fires, with its settings, in job order, then the test
    coupon's. Raises DesignError when a material has no setting for a process its paths need."""
    return file_rows(laminate) + coupon_rows(laminate, coupon)


def file_rows(laminate: Laminate) -> list[SettingRow]:
    """The rows of the build's own files (all but the coupon), each setting at its layer's thickness."""
    design = laminate.design
    layers = {layer.name: layer for layer in design.layers}
    rigid = next(layer for layer in design.layers if layer.role == "rigid")
    rows: list[SettingRow] = []
    barb_layers = {holes: layer for _, layer, holes in barb_hole_layers(laminate)}
    for file in cut_files(laminate):
        if file.layer is None:
            continue
        if file.layer == FIXTURE_LAYER:
            plate = design.fixtures.plate
            rows += _material_rows(laminate, file.name, file.layer, plate.material, plate.thickness_mm,
                                   ("fixtures", "plate", "material"))
        elif file.layer == RELEASE_LAYER:
            settings = release_settings(design)
            kerfs = {FILM_CUT: laminate.kerf_mm[RELEASE_LAYER], BRIDGE_CUT: laminate.kerf_mm[rigid.name]}
            what = {FILM_CUT: "pouch films and adhesive edge (bonded stack)", BRIDGE_CUT: "whole bonded stack at each bridge"}
            weld = {FILM_CUT: release_weld_width_mm(design), BRIDGE_CUT: None}
            used = _used(laminate, RELEASE_LAYER)  # the release layer has only the release processes
            focus = bed_of(laminate, RELEASE_LAYER).focus_height_mm
            for process in (p for p in RELEASE_PROCESSES if p in used):
                rows.append(_row(file.name, RELEASE_LAYER, what[process], process, settings[process], kerfs[process],
                                 weld[process], focus))
        elif file.layer in barb_layers:
            pouch = layers[barb_layers[file.layer]]
            setting = at_thickness(barb_hole_setting(design.material_of(pouch)), "cut", pouch.thickness_mm)
            material = f"{pouch.material}, the outer ply alone"
            rows.append(_row(file.name, file.layer, material, "cut", setting, laminate.kerf_mm[file.layer], None,
                             bed_of(laminate, file.layer).focus_height_mm))
        else:
            layer = layers[file.layer]
            rows += _material_rows(laminate, file.name, layer.name, layer.material, layer.total_thickness_mm,
                                   ("materials", layer.material, "laser"))
    return rows


def coupon_rows(laminate: Laminate, coupon: Coupon | None = None) -> list[SettingRow]:
    """The test coupon's rows: per stock block (``layer`` is the stock; its DXF layers are
    ``<stock>_<process>``) and process, each setting at the stock's thickness, not
    kerf-compensated (kerf 0); then the test joint's, exactly the rows its own files would
    have, on layers ``joint_<layer>``. ``coupon``: the design's, if already built."""
    design = laminate.design
    coupon = coupon or build_coupon(design)
    library = design.material_library
    rows = []
    for stock in coupon.stocks:
        used = {p.process for p in coupon.paths if p.layer == stock.layer}
        material = library[stock.material]
        focus = coupon_bed(design, stock.material, stock.thickness_mm).focus_height_mm
        for process in (p for p in PROCESS_ORDER if p in used):
            weld: float | None = None
            if process == FILM_CUT:
                setting = film_cut_setting(_needed(design, stock.material, "cut_bond", stock.thickness_mm), 1, False)
                weld = material.weld_width_mm("cut_bond")
            else:
                setting = _needed(design, stock.material, process, stock.thickness_mm)  # type: ignore[arg-type]  # no release process here
                weld = material.weld_width_mm(process) if process in BOND_PROCESSES else None
            rows.append(_row(COUPON_FILE, stock.layer, stock.material, process, setting, 0.0, weld, focus))
    for row in file_rows(coupon.test_joint):
        rows.append(replace(row, file=COUPON_FILE, layer=TEST_JOINT_PREFIX + row.layer))
    return rows


def _needed(design: Design, material: str, process: Process, thickness_mm: float) -> LaserSetting:
    setting = design.material_library[material].setting_for(process, thickness_mm)
    if setting is None:
        raise design.error(f"the coupon needs a {process!r} laser setting for material {material!r}",
                           ("materials", material, "laser"))
    return setting


def _row(file: str, layer: str, material: str, process: PathProcess, setting: LaserSetting, kerf_mm: float,
         bond_width_mm: float | None, focus_height_mm: float | None) -> SettingRow:
    pen = PROCESS_PENS[process]
    return SettingRow(
        file=file, layer=layer, material=material, process=process, colour=pen.name,
        rgb="{},{},{}".format(*pen.rgb), aci=pen.aci, power_pct=setting.power_pct,
        speed_pct=setting.speed_pct, ppi=setting.ppi, passes=setting.passes,
        focus_height_mm=None if focus_height_mm is None else round(focus_height_mm, 6), kerf_mm=kerf_mm,
        bond_width_mm=bond_width_mm, source=setting.source,
    )


def write_settings(laminate: Laminate, out: Path, coupon: Coupon | None = None) -> None:
    rows = setting_rows(laminate, coupon)
    folder = out / "cut"
    folder.mkdir(parents=True, exist_ok=True)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(asdict(rows[0])), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(asdict(row))
    (folder / "cut_settings.csv").write_text(buffer.getvalue(), encoding="utf-8")
    units = {
        "power_pct": "%", "speed_pct": "%", "ppi": "pulses per inch",
        "kerf_mm": "mm; cut paths are offset by half of it, bond and mark paths are not",
        "bond_width_mm": "mm; the weld width the design rules assumed (empty: not a weld)",
        "focus_height_mm": "mm; the material's top above the laser bed (fixture plate + backing + material): the "
                           "thickness to enter where the laser focuses by thickness",
    }
    document = {"stamp": stamp(laminate.design), "units": units, "settings": [asdict(r) for r in rows]}
    (folder / "cut_settings.json").write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")
