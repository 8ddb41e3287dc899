"""Laser settings sheets: ``cut/cut_settings.csv`` and ``cut/cut_settings.json``.

One row per file and process it fires: the pen (colour name, RGB, ACI) the paths are drawn with,
the power, speed, PPI and passes to give that pen in the laser driver, the focus height (the
material's top above the laser bed: plate, backing and material, :mod:`export.bed`), the kerf the paths are
compensated for, the weld width the design rules assumed (bond processes and the release film
cut), and where the values come from. The registration layer never fires and has no row. The
test coupon's rows come last, one per material and process (see :mod:`laminate.coupon`).
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict, dataclass
from pathlib import Path

from export.bed import bed_of, coupon_bed
from export.files import COUPON_FILE, cut_files
from export.pens import PROCESS_ORDER, PROCESS_PENS
from laminate.coupon import build_coupon
from laminate.geometry import RELEASE_LAYER, Laminate, barb_hole_layers
from laminate.ports import barb_hole_setting
from laminate.provenance import stamp
from laminate.registration import FIXTURE_LAYER
from laminate.release import BRIDGE_CUT, FILM_CUT, release_settings, release_weld_width_mm
from laminate.stack import BOND_PROCESSES, LaserSetting, Material, PathProcess, ReleaseProcess, film_cut_setting
from laminate.yamlio import FieldPath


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


def _material_rows(laminate: Laminate, file: str, layer: str, key: str, material: Material, where: FieldPath) -> list[SettingRow]:
    rows = []
    focus = bed_of(laminate, layer).focus_height_mm
    for process in _used(laminate, layer):
        setting = material.laser.get(process)  # type: ignore[arg-type]  # a release process is not a key: None
        if setting is None:
            raise laminate.design.error(
                f"layer {layer!r} needs a {process!r} laser setting but material {key!r} has none", where,
            )
        weld = material.weld_width_mm(process) if process in BOND_PROCESSES else None
        rows.append(_row(file, layer, key, process, setting, laminate.kerf_mm[layer], weld, focus))
    return rows


def setting_rows(laminate: Laminate) -> list[SettingRow]:
    """Every (file, process) the build fires, with its settings, in job order. Raises
    DesignError when a material has no setting for a process its paths need."""
    design = laminate.design
    layers = {layer.name: layer for layer in design.layers}
    rigid = next(layer for layer in design.layers if layer.role == "rigid")
    rows: list[SettingRow] = []
    barb_layers = {holes: layer for _, layer, holes in barb_hole_layers(laminate)}
    for file in cut_files(laminate):
        if file.layer is None:
            continue
        if file.layer == FIXTURE_LAYER:
            key = design.fixtures.plate.material
            rows += _material_rows(laminate, file.name, file.layer, key, design.material_library[key],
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
            setting = barb_hole_setting(design.material_of(pouch))
            material = f"{pouch.material}, the outer ply alone"
            rows.append(_row(file.name, file.layer, material, "cut", setting, laminate.kerf_mm[file.layer], None,
                             bed_of(laminate, file.layer).focus_height_mm))
        else:
            layer = layers[file.layer]
            rows += _material_rows(laminate, file.name, layer.name, layer.material, design.material_of(layer),
                                   ("materials", layer.material, "laser"))
    return rows + coupon_rows(laminate)


def coupon_rows(laminate: Laminate) -> list[SettingRow]:
    """The test coupon's rows: per material block (``layer`` is the material; its DXF layers
    are ``<material>_<process>``) and process. Its paths are not kerf-compensated (kerf 0)."""
    design = laminate.design
    coupon = build_coupon(design)
    library = design.material_library
    rows = []
    for material in dict.fromkeys(p.layer for p in coupon.paths):
        used = {p.process for p in coupon.paths if p.layer == material}
        bed = coupon_bed(design, material)
        for process in (p for p in PROCESS_ORDER if p in used):
            if process == FILM_CUT:
                setting = film_cut_setting(library[material].laser["cut_bond"], 1, False)
                weld: float | None = release_weld_width_mm(design)
            else:
                own = library[material].laser.get(process)  # type: ignore[arg-type]  # a release process is not a key: None
                if own is None:
                    raise design.error(f"the coupon needs a {process!r} laser setting for material {material!r}",
                                       ("materials", material, "laser"))
                setting = own
                weld = library[material].weld_width_mm(process) if process in BOND_PROCESSES else None
            rows.append(_row(COUPON_FILE, material, material, process, setting, 0.0, weld,
                             bed.focus_height_mm if bed is not None else None))
    return rows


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


def write_settings(laminate: Laminate, out: Path) -> None:
    rows = setting_rows(laminate)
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
    document = {"stamp": stamp(laminate), "units": units, "settings": [asdict(r) for r in rows]}
    (folder / "cut_settings.json").write_text(json.dumps(document, indent=2, sort_keys=True) + "\n", encoding="utf-8")
