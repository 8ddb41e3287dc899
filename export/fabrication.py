"""``fabrication.md``: the operator's sheet. It opens with the job table (one row per cut file, in
the order to run them), then how to keep each file's pens in order and every job registered, the
layers and their settings, and the steps from a blank plate to a released, plumbed laminate
(thesis chapter 1): fixture, sheets, stack, release, then sensors, then tubes."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from shapely.geometry import LineString

from export.coupon_sheet import coupon_section
from export.files import FIXTURE_FILE, RELEASE_FILE, VIEW_FILE, cut_file_name
from export.jobs import job_table, jobs
from export.pens import LIGHTBURN_LAYER, REGISTRATION_PEN
from export.ports_sheet import barb_step, ports_section, tube_step
from export.settings import setting_rows
from laminate.geometry import RELEASE_LAYER, Laminate
from laminate.geometry import Path as LaserPath
from laminate.provenance import stamp_line
from laminate.registration import REGISTRATION_FRAME_MARGIN_MM, REGISTRATION_LAYER, registration_frame
from laminate.release import release_weld_width_mm
from laminate.stack import TABLE_1_LASER, TABLE_1_LENS

# Thesis 1.1: the two TPU plies are weakly bonded in a heat press before the laser bonds them.
HEAT_PRESS = "77 C for 120 s (HobbyLite heat press, thesis 1.1)"
# Pins stand this far proud of the fixture plate: enough to hold the ~0.5 mm stack, low enough
# for the laser head to pass over them (assumption).
PIN_PROUD_MM = 1.5


def _order_notes(laminate: Laminate) -> list[str]:
    reg = REGISTRATION_PEN
    return [
        "",
        f"Settings are for a {TABLE_1_LASER} (thesis Table 1), with a {TABLE_1_LENS}. "
        "Focus on the top surface of what lies on the bed: enter the thickness above (ULS: the table focuses by it) "
        "or set the focus with the gauge.",
        "",
        "**Running each file's pens in order** (marks → bonds → cuts; in the release, films → bridges):",
        "",
        "- *ULS driver*: vector paths are cut in the order they are drawn, whatever their colour. Every file is drawn in "
        "job order (marks, then bonds, then cuts from the inside out, the sheet outline last), so import each DXF whole "
        "at 1:1 in millimetres, do not re-order or sort it, and switch off any vector sorting the driver offers. Give "
        "each pen its row of `cut/cut_settings.csv`.",
        "- *LightBurn*: each colour becomes a layer of its palette "
        f"({', '.join(f'{c} {n}' for n, c in LIGHTBURN_LAYER.items())}), "
        "and the layers run in the order of the Cuts / Layers list, by default the palette order: the blue cut-and-bond "
        "(C01) would cut a pouch sheet free before its green bonds (C03) were welded. Move the layers (arrow buttons) "
        "into the order of the *pens* column above, keep *Order by layer* and *Cut inner shapes first* on in the "
        "Optimization Settings.",
        f"- *Registration*: every file also carries, on DXF layer `{REGISTRATION_LAYER}` in {reg.name} "
        f"({reg.hex}, LightBurn {LIGHTBURN_LAYER[reg.name]}), the alignment holes and a frame "
        f"{REGISTRATION_FRAME_MARGIN_MM:g} mm outside the sheet. It must never fire: ULS, set the {reg.name} pen to "
        f"SKIP; LightBurn, set layer {LIGHTBURN_LAYER[reg.name]} to Output off. No row of the settings gives it power.",
        "- *Face up*: every sheet is cut face up exactly as drawn and never mirrored, the bottom layers included (each "
        "file is its layer seen from above, as it lies in the stack); the asymmetric hole pattern stops a flipped sheet "
        "going onto the pins.",
    ]


def _registration_notes(laminate: Laminate) -> list[str]:
    minx, miny, maxx, maxy = registration_frame(laminate.sheet).bounds
    fixtures = laminate.design.fixtures
    return [
        "",
        "**Registration.** Every file has the same extents, the registration frame: "
        f"`$EXTMIN` ({minx:.3f}, {miny:.3f}) to `$EXTMAX` ({maxx:.3f}, {maxy:.3f}) mm. Cut `cut/{FIXTURE_FILE}` first on a "
        f"plate blank taped to the bed and leave it there: its {len(laminate.holes)} pin holes "
        f"({fixtures.plate.pin_hole_diameter_mm:g} mm, for 1/8 in dowels) are then exactly where every layer's "
        f"{fixtures.alignment_hole_diameter_mm:g} mm alignment holes are cut. Place every later file exactly as the "
        "fixture was placed: in LightBurn select everything, the registration frame included, and give the selection "
        "the same X, Y position for every file (Start From: Absolute Coords); with the ULS driver print every file from "
        "the same drawing program with the same page placement. Check with the red pointer that a pin sits in a "
        "registration hole before each job. If the plate moves, cut a new one.",
    ]


def _layers_table(laminate: Laminate) -> list[str]:
    design = laminate.design
    lines = ["## Layers, top to bottom", "", "| # | layer | material | thickness | file |", "|---|---|---|---|---|"]
    for index, layer in enumerate(design.layers, start=1):
        thickness = f"{layer.plies} x {layer.thickness_mm:g} mm" if layer.plies > 1 else f"{layer.thickness_mm:g} mm"
        what = design.material_of(layer).stock_name(layer.thickness_mm, layer.plies, layer.material)
        lines.append(f"| {index} | {layer.name} | {what} | {thickness} | `cut/{cut_file_name(index, layer.name)}` |")
    total = sum(layer.total_thickness_mm for layer in design.layers)
    lines += [
        f"| - | release | the bonded stack | {total:.3f} mm | `cut/{RELEASE_FILE}` |",
        f"| - | fixture | {design.fixtures.plate.material} plate | {design.fixtures.plate.thickness_mm:g} mm "
        f"| `cut/{FIXTURE_FILE}` |",
        "",
    ]
    return lines


def _settings_table(laminate: Laminate) -> list[str]:
    lines = [
        "## Laser settings",
        "",
        "Assign each pen colour its settings in the laser driver (ULS: by exact colour).",
        "",
        "| file | process | pen | RGB | power % | speed % | PPI | passes | kerf mm | weld mm | source |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in setting_rows(laminate):
        weld = "-" if row.bond_width_mm is None else f"{row.bond_width_mm:g}"
        lines.append(
            f"| `{row.file}` | {row.process} | {row.colour} | {row.rgb} | {row.power_pct:g} | {row.speed_pct:g} | {row.ppi} "
            f"| {row.passes} | {row.kerf_mm:g} | {weld} | {row.source} |"
        )
    return lines


def _length_mm(paths: Iterable[LaserPath]) -> float:
    """The total length of the lines among ``paths`` (every release cut is one), mm."""
    return sum(p.shape.length for p in paths if isinstance(p.shape, LineString))


def _compensation_notes(laminate: Laminate) -> list[str]:
    design = laminate.design
    pouch = next(layer for layer in design.layers if layer.role == "pouch")
    weld = design.material_of(pouch).weld_width_mm("bond")
    width = design.channels.width_mm
    film = laminate.paths_of(RELEASE_LAYER, "film_cut")
    bridges = laminate.paths_of(RELEASE_LAYER, "bridge_cut")
    return [
        "",
        "Kerf compensation: every cut path is offset by half the kerf above (cut-outs and holes drawn smaller, "
        "the sheet and the release outline larger) so parts come out at nominal size; bond and mark paths are not offset. "
        "The release film cut uses the films' kerf, its bridge cut the rigid layer's. Measure the kerf with a test square "
        "and set `kerf_mm` per material.",
        "",
        f"Welds: every bond line is the centre of a weld (`bond_width_mm`, {weld:g} mm here), and the design rules count it: "
        f"a channel drawn {width:g} mm wide leaves a {width - weld:g} mm passage, and neighbouring welds keep clear film "
        f"between their edges. The release film cut leaves a {release_weld_width_mm(design):g} mm melt along the part edge. "
        "Measure your welds on a test strip and set `bond_width_mm` on each bond setting.",
        "",
        f"Release: the film cut follows the whole part outline ({_length_mm(film):.1f} mm); the FR4 cut "
        f"runs only across the {len(laminate.bridges)} bridges ({_length_mm(bridges):.1f} mm in all, "
        f"{design.fixtures.release.bridge_overlap_mm:g} mm past each side of a bridge), where the moat left FR4 to cut.",
        "",
    ]


def _steps(laminate: Laminate) -> list[str]:
    design = laminate.design
    fixtures = design.fixtures
    n_sensors = sum(len(layout.sensor_pads) for layout in laminate.layouts.values())
    gaps = ", ".join(f"{j.name}: {j.spec.gap_mm:g} mm" for j in laminate.linkage.joints)
    sheet_jobs = [job.order for job in jobs(laminate) if job.file not in (FIXTURE_FILE, RELEASE_FILE)]
    return [
        "## Steps",
        "",
        f"1. **Fixture** (once per bed set-up). Tape a {fixtures.plate.thickness_mm:g} mm {fixtures.plate.material} blank "
        "to the bed, "
        f"cut `cut/{FIXTURE_FILE}` and leave the plate there. Press {len(laminate.holes)} dowel pins into its holes from below, "
        f"about {PIN_PROUD_MM:g} mm proud; pull them out for the sheet jobs ({min(sheet_jobs)}-{max(sheet_jobs)}), "
        "each sheet laid flat over the scored outline.",
        f"2. **Pouch sheets.**{barb_step(laminate)} For each pouch layer, heat-press two TPU plies together at {HEAT_PRESS}. "
        "Cut it with its file: the green `bond` paths seal each pouch and its channel, the blue `cut_bond` paths cut the sheet, "
        "the alignment holes and the sensor windows while sealing their edges.",
        "3. **Rigid sheet.** Cut the FR4 with its file. Each link stays held to the frame by its bridges; "
        f"the gaps ({gaps}) are cut through.",
        "4. **Adhesive sheets.** Cut each adhesive sheet on its liner; weed the cut-outs, which include every pouch's "
        "inflating region.",
        "5. **Stack on the fixture's pins**, in the laser, pins in. From the bottom: "
        + ", ".join(layer.name for layer in reversed(design.layers))
        + ", each face up as it was cut. Remove each adhesive liner just before the next layer goes on and roll each layer "
        "down firmly. Nothing else goes on yet: the bottom windows face the plate, and anything in them would stop the "
        "stack lying flat on the pins.",
        f"6. **Release.** Without moving the stack, run `cut/{RELEASE_FILE}`: the yellow film cut along the part outline, "
        f"then the orange cut across each of the {len(laminate.bridges)} bridges. Lift the part out; "
        "the frame stays on the pins.",
        f"7. **Sensors.** Bond one liquid-metal sensor in each window ({n_sensors} in all), on the adhesive exposed through it, "
        "across the gap, on the mark of the rigid layer; run the leads away from the part edge.",
        tube_step(laminate),
        "",
    ]


def fabrication_text(laminate: Laminate) -> str:
    design = laminate.design
    lines = [f"# Fabrication sheet: {design.name}", "", f"_{stamp_line(laminate)}_", "", "## Jobs, in order", ""]
    lines += job_table(laminate)
    lines += _order_notes(laminate) + _registration_notes(laminate) + [""] + coupon_section(laminate)
    if design.description:
        lines += [design.description.strip(), ""]
    lines += _layers_table(laminate) + _settings_table(laminate) + _compensation_notes(laminate)
    lines += _steps(laminate) + ports_section(laminate)
    lines += ["", f"`cut/{VIEW_FILE}` holds every layer together, for viewing only."]
    return "\n".join(lines) + "\n"


def write_fabrication_sheet(laminate: Laminate, out: Path) -> None:
    (out / "fabrication.md").write_text(fabrication_text(laminate), encoding="utf-8")
