"""The laser jobs of a build, one per cut file, in the order an operator runs them: what goes on
the bed, the thickness to enter, the settings' provenance, focus, pens in order, passes, air
assist, backing and which side is up. ``fabrication.md`` opens with them as a table.

Air assist and backing are not in the thesis: each is a named assumption below, to be checked on
scrap with the laser at hand.
"""

from __future__ import annotations

from dataclasses import dataclass

from export.files import VIEW_FILE, cut_files
from export.pens import LIGHTBURN_LAYER
from export.settings import SettingRow, setting_rows
from laminate.geometry import RELEASE_LAYER, Laminate, barb_hole_layers, face_of_layer
from laminate.registration import FIXTURE_LAYER
from laminate.stack import DERIVED, TABLE_1

LASER = "PLS6MW"
LENS = "2.0 in lens"
FOCUS = {"release": "top of the stack", "fixture": "top of the plate"}
FOCUS_DEFAULT = "top of the sheet"
# Thin film flutters and lifts off the plate in an air jet, so film jobs run without it; the FR4
# and the plate are cut with it to clear fumes and debris from the kerf (assumptions).
AIR_ASSIST = {
    "pouch": "off (the film would flutter off the plate)",
    "adhesive": "off",
    "rigid": "on",
    "release": "off for the film cut; on for the bridge cut if your driver sets air per pen",
    "fixture": "on",
}
# What lies under each sheet: film on paper, so the bottom ply cannot weld to the plate; the
# release on the bare plate, as stacked on its pins (assumptions).
BACKING = {
    "pouch": "a sheet of plain paper on the fixture plate, pins out",
    "adhesive": "its liner, on a sheet of paper on the fixture plate, pins out",
    "rigid": "the fixture plate, pins out",
    "release": "the fixture plate, pins in: the stack as built on them",
    "fixture": "the laser bed: tape the plate blank down; it stays there for every later job",
}


@dataclass(frozen=True)
class Job:
    order: int
    file: str
    on_the_bed: str
    thickness_mm: float
    settings_from: str
    """laser, lens, and which of the file's settings come from Table 1"""
    focus: str
    pens: str
    """the file's processes in the order they run: pen (LightBurn layer) process"""
    passes: str
    air_assist: str
    backing: str
    side_up: str


def _provenance(rows: list[SettingRow]) -> str:
    """Laser and lens, and which of the file's settings are Table 1's, derived from it, or assumed."""
    def kind(row: SettingRow) -> str:
        if row.source.startswith(TABLE_1):
            return "Table 1"
        return "derived from Table 1" if row.source.startswith(DERIVED) else "assumed"

    groups: dict[str, list[str]] = {}
    for row in rows:
        groups.setdefault(kind(row), []).append(row.process)
    where = next(iter(groups)) if len(groups) == 1 else "; ".join(f"{k} ({', '.join(v)})" for k, v in groups.items())
    return f"{LASER}, {LENS}: {where}"


def _pens(rows: list[SettingRow]) -> tuple[str, str]:
    pens = " → ".join(f"{row.colour} ({LIGHTBURN_LAYER[row.colour]}) {row.process}" for row in rows)
    passes = ", ".join(f"{row.process} {row.passes}" for row in rows)
    return pens, passes


def _what(laminate: Laminate, layer: str) -> tuple[str, str, float, str]:
    """(role, what lies on the bed, thickness to enter in mm, which side up) of a job's layer."""
    design = laminate.design
    if layer == FIXTURE_LAYER:
        plate = design.fixtures.plate
        text = design.material_library[plate.material].stock_name(plate.thickness_mm, key=plate.material)
        return "fixture", f"{text}, at least 20 mm larger than the frame each way", plate.thickness_mm, "either"
    if layer == RELEASE_LAYER:
        total = sum(layer.total_thickness_mm for layer in design.layers)
        return "release", "the bonded stack, on the pins", total, f"{design.layers[0].name} up, as stacked"
    barbs = {holes: pouch for _, pouch, holes in barb_hole_layers(laminate)}
    if layer in barbs:
        spec = next(s for s in design.layers if s.name == barbs[layer])
        outer = "upper" if face_of_layer(design, spec.name) == "top" else "lower"
        return (
            "pouch", f"a single ply of {spec.material} film, not pressed: the {outer} (outer) ply of layer {spec.name}",
            spec.thickness_mm,
            "as drawn; it goes on the outside when the plies are pressed",
        )
    spec = next(s for s in design.layers if s.name == layer)
    material = design.material_of(spec)
    what = material.stock_name(spec.thickness_mm, spec.plies, spec.material)
    if spec.role == "adhesive":
        what = f"{what}, on its liner (add the liner to the thickness)"
    face = face_of_layer(design, layer)
    side = "face up as drawn, never mirrored"
    if face == "bottom":
        side += " (the drawing is this layer seen from above, as it lies in the stack)"
    return spec.role, what, spec.total_thickness_mm, side


def jobs(laminate: Laminate) -> list[Job]:
    """Every laser job of the build, in the order to run them."""
    rows = setting_rows(laminate)
    out = []
    for order, file in enumerate((f for f in cut_files(laminate) if f.layer is not None), start=1):
        mine = [row for row in rows if row.file == file.name]
        role, what, thickness, side = _what(laminate, file.layer)  # type: ignore[arg-type]
        pens, passes = _pens(mine)
        focus = FOCUS.get(role, FOCUS_DEFAULT)
        out.append(Job(order, file.name, what, thickness, _provenance(mine), focus, pens, passes, AIR_ASSIST[role], BACKING[role],
                       side))
    return out


def job_table(laminate: Laminate) -> list[str]:
    """The job table as Markdown lines, with the file that is never cut last."""
    lines = [
        "| # | file | on the bed | thickness to enter | settings made on | focus on | pens, in the order they run | passes "
        "| air assist | backing | side up |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for job in jobs(laminate):
        lines.append(
            f"| {job.order} | `cut/{job.file}` | {job.on_the_bed} | {job.thickness_mm:.3g} mm | {job.settings_from} "
            f"| {job.focus} "
            f"| {job.pens} | {job.passes} | {job.air_assist} | {job.backing} | {job.side_up} |"
        )
    lines.append(f"| - | `cut/{VIEW_FILE}` | never cut: every layer together, for viewing | - | - | - | - | - | - | - | - |")
    return lines
