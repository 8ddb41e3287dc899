"""The laser jobs of a build, one per cut file, in the order an operator runs them: what goes on
the bed, the thickness to enter (the focus height: plate, backing and material, :mod:`export.bed`),
the settings' provenance, focus, pens in order, passes, air assist, backing, hold-down and which
side is up. ``fabrication.md`` opens with them as a table.

Air assist, backing and hold-down are not in the thesis: each is a named assumption below, to be
checked on scrap with the laser at hand.
"""

from __future__ import annotations

from dataclasses import dataclass

from export.bed import Bed, bed_of
from export.files import VIEW_FILE, cut_files
from export.pens import LIGHTBURN_LAYER
from export.settings import SettingRow, file_rows
from laminate.design.stack import DERIVED, TABLE_1
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate, barb_hole_layers, face_of_layer
from laminate.layout.layers.registration import FIXTURE_LAYER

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
# Where the backing (export.bed) lies and what holds it: pins out for the sheets, which need no
# registration (each cuts its own alignment holes); for the release the paper goes on first,
# pressed down over the pins so they pierce it, and the stack is built on it.
BACKING_PLACE = {
    "pouch": "on the fixture plate, pins out",
    "adhesive": "on the fixture plate, pins out",
    "rigid": "on the fixture plate, pins out",
    "release": "pressed down over the pins so they pierce it, before the first layer goes on: the stack is built on it",
}
# With air assist off nothing blows the film about, but thin film curls, which lifts it off focus
# and moves its holes: a strip of masking tape on each corner of the stock, outside the sheet
# outline (the outermost path) by at least HOLD_DOWN_CLEAR_MM, holds it flat (assumption).
HOLD_DOWN_CLEAR_MM = 5.0
HOLD_DOWN = {
    "pouch": f"tape each corner of the stock at least {HOLD_DOWN_CLEAR_MM:g} mm outside the scored sheet outline",
    "adhesive": f"tape each corner of the stock at least {HOLD_DOWN_CLEAR_MM:g} mm outside the scored sheet outline",
    "rigid": f"tape each corner of the stock at least {HOLD_DOWN_CLEAR_MM:g} mm outside the scored sheet outline",
    "release": "the pins, and the rolled-down layers; no tape on the stack",
    "fixture": "tape the blank to the bed at its corners, outside the frame",
}


@dataclass(frozen=True)
class Job:
    order: int
    file: str
    on_the_bed: str
    thickness_mm: float
    """the thickness to enter: the focus height, the material's top above the laser bed, mm"""
    settings_from: str
    """laser, lens, and which of the file's settings come from Table 1"""
    focus: str
    pens: str
    """the file's processes in the order they run: pen (LightBurn layer) process"""
    passes: str
    air_assist: str
    backing: str
    hold_down: str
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


def _backing(role: str, bed: Bed) -> str:
    if bed.backing is None:
        return "the laser bed: tape the plate blank down; it stays there for every later job"
    return f"{bed.backing.what}, {BACKING_PLACE[role]}"


def _what(laminate: Laminate, layer: str) -> tuple[str, str, str]:
    """(role, what lies on the bed, which side up) of a job's layer."""
    design = laminate.design
    if layer == FIXTURE_LAYER:
        plate = design.fixtures.plate
        text = design.material_library[plate.material].stock_name(plate.thickness_mm, key=plate.material)
        return "fixture", f"{text}, at least 20 mm larger than the frame each way", "either"
    if layer == RELEASE_LAYER:
        return "release", "the bonded stack, on the pins", f"{design.layers[0].name} up, as stacked"
    barbs = {holes: pouch for _, pouch, holes in barb_hole_layers(laminate)}
    if layer in barbs:
        spec = next(s for s in design.layers if s.name == barbs[layer])
        outer = "upper" if face_of_layer(design, spec.name) == "top" else "lower"
        return (
            "pouch", f"a single ply of {spec.material} film, not pressed: the {outer} (outer) ply of layer {spec.name}",
            "as drawn; it goes on the outside when the plies are pressed",
        )
    spec = next(s for s in design.layers if s.name == layer)
    material = design.material_of(spec)
    what = material.stock_name(spec.thickness_mm, spec.plies, spec.material)
    bottom = face_of_layer(design, layer) == "bottom"
    seen = " (the drawing is this layer seen from above, as it lies in the stack)" if bottom else ""
    if spec.role == "adhesive":
        liner = material.liner_of_adhesive()
        if liner.form == "single":
            return spec.role, f"{what}, on its one liner ({liner.thickness_mm:g} mm), liner down, adhesive up", (
                "adhesive up: the file is mirrored (this layer seen from below); through-cut, adhesive and liner; "
                "turned over left to right onto the stack, adhesive down"
            )
        what = f"{what}, between its two liners ({liner.thickness_mm:g} mm each)"
        return spec.role, what, f"face up as drawn, never mirrored{seen}; through-cut, adhesive and both liners"
    return spec.role, what, f"face up as drawn, never mirrored{seen}"


def jobs(laminate: Laminate) -> list[Job]:
    """Every laser job of the build, in the order to run them."""
    rows = file_rows(laminate)  # the part's files' rows (the coupon is not a job of the part)
    out = []
    for order, file in enumerate((f for f in cut_files(laminate) if f.layer is not None), start=1):
        mine = [row for row in rows if row.file == file.name]
        role, what, side = _what(laminate, file.layer)  # type: ignore[arg-type]
        pens, passes = _pens(mine)
        focus = FOCUS.get(role, FOCUS_DEFAULT)
        bed = bed_of(laminate, file.layer)  # type: ignore[arg-type]
        out.append(Job(order, file.name, what, bed.focus_height_mm, _provenance(mine), focus, pens, passes, AIR_ASSIST[role],
                       _backing(role, bed), HOLD_DOWN[role], side))
    return out


def job_table(laminate: Laminate) -> list[str]:
    """The job table as Markdown lines, with the file that is never cut last."""
    lines = [
        "| # | file | on the bed | thickness to enter | settings made on | focus on | pens, in the order they run | passes "
        "| air assist | backing | hold-down | side up |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for job in jobs(laminate):
        lines.append(
            f"| {job.order} | `cut/{job.file}` | {job.on_the_bed} | {job.thickness_mm:.3f} mm | {job.settings_from} "
            f"| {job.focus} "
            f"| {job.pens} | {job.passes} | {job.air_assist} | {job.backing} | {job.hold_down} | {job.side_up} |"
        )
    lines.append(f"| - | `cut/{VIEW_FILE}` | never cut: every layer together, for viewing | - | - | - | - | - | - | - | - | - |")
    return lines
