"""``fabrication.md``: the operator's sheet. It opens with the job table (one row per cut file, in
the order to run them), then how to keep each file's pens in order and every job registered, the
layers and their settings, and the steps from a blank plate to a released, plumbed laminate
(thesis chapter 1): fixture, sheets, stack, release, then sensors, then tubes."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from shapely.geometry import LineString

from export.coupon_sheet import coupon_section
from export.files import FIXTURE_FILE, RELEASE_FILE, VIEW_FILE, cut_files
from export.jobs import job_table
from export.pens import LIGHTBURN_LAYER, REGISTRATION_PEN
from export.ports_sheet import ports_section
from export.settings import setting_rows
from export.steps import steps
from laminate.design.provenance import stamp_line
from laminate.design.release_settings import release_weld_width_mm
from laminate.design.stack import TABLE_1_LASER, TABLE_1_LENS
from laminate.layout.coupon import Coupon
from laminate.layout.layers.assemble import edge_mouths
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate
from laminate.layout.layers.paths import Path as LaserPath
from laminate.layout.layers.registration import REGISTRATION_FRAME_MARGIN_MM, REGISTRATION_LAYER, registration_frame
from laminate.layout.layers.release import film_cut_gaps


def _order_notes(laminate: Laminate) -> list[str]:
    reg = REGISTRATION_PEN
    return [
        "",
        f"Settings are for a {TABLE_1_LASER} (thesis Table 1), with a {TABLE_1_LENS}. "
        "Focus on the top surface of what lies on the bed. The *thickness to enter* above is that surface's height above "
        f"the laser bed: the {laminate.design.fixtures.plate.thickness_mm:g} mm fixture plate, plus the backing sheet on it, "
        "plus the material (an adhesive with its liners); for the fixture job, the plate alone. Enter it as the material "
        "thickness (ULS: the table focuses by it), or set the focus with the gauge on that surface.",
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
        "- *Face up*: every sheet is cut face up exactly as drawn, the bottom layers included (each file is its layer seen "
        "from above, as it lies in the stack), but for a single-lined adhesive: its file (`_mirrored`) is the layer seen "
        "from below, cut adhesive up and turned over left to right onto the stack. The asymmetric hole pattern lets a "
        "sheet onto all four pins only the right way up.",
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
        "the same drawing program with the same page placement. Before the release, check with the red pointer that each "
        "pin sits in a registration hole. If the plate moves, cut a new one.",
    ]


def _layers_table(laminate: Laminate) -> list[str]:
    design = laminate.design
    lines = ["## Layers, top to bottom", "", "| # | layer | material | thickness | file |", "|---|---|---|---|---|"]
    names = {f.layer: f.name for f in cut_files(laminate)}
    for index, layer in enumerate(design.layers, start=1):
        thickness = f"{layer.plies} x {layer.thickness_mm:g} mm" if layer.plies > 1 else f"{layer.thickness_mm:g} mm"
        material = design.material_of(layer)
        what = material.stock_name(layer.thickness_mm, layer.plies, layer.material)
        if layer.role == "adhesive":
            liner = material.liner_of_adhesive()
            what += f", {liner.form}-lined"
            thickness += f" (+ {liner.count} x {liner.thickness_mm:g} mm liner)"
        lines.append(f"| {index} | {layer.name} | {what} | {thickness} | `cut/{names[layer.name]}` |")
    total = sum(layer.total_thickness_mm for layer in design.layers)
    lines += [
        f"| - | release | the bonded stack | {total:.3f} mm | `cut/{RELEASE_FILE}` |",
        f"| - | fixture | {design.fixtures.plate.material} plate | {design.fixtures.plate.thickness_mm:g} mm "
        f"| `cut/{FIXTURE_FILE}` |",
        "",
    ]
    return lines


def _settings_table(laminate: Laminate, coupon: Coupon | None) -> list[str]:
    lines = [
        "## Laser settings",
        "",
        "Assign each pen colour its settings in the laser driver (ULS: by exact colour).",
        "",
        "| file | process | pen | RGB | power % | speed % | PPI | passes | kerf mm | weld mm | source |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in setting_rows(laminate, coupon):
        weld = "-" if row.bond_width_mm is None else f"{row.bond_width_mm:g}"
        lines.append(
            f"| `{row.file}` | {row.process} | {row.colour} | {row.rgb} | {row.power_pct:g} | {row.speed_pct:g} | {row.ppi} "
            f"| {row.passes} | {row.kerf_mm:g} | {weld} | {row.source} |"
        )
    return lines


def _length_mm(paths: Iterable[LaserPath | LineString]) -> float:
    """The total length of the lines among ``paths`` (every release cut is one), mm."""
    shapes = [p if isinstance(p, LineString) else p.shape for p in paths]
    return sum(s.length for s in shapes if isinstance(s, LineString))


def _compensation_notes(laminate: Laminate) -> list[str]:
    design = laminate.design
    pouch = next(layer for layer in design.layers if layer.role == "pouch")
    weld = design.material_of(pouch).weld_width_mm("bond")
    width = design.channels.width_mm
    film = laminate.paths_of(RELEASE_LAYER, "film_cut")
    gaps = film_cut_gaps(design, laminate.linkage.outline, edge_mouths(laminate.linkage.outline, laminate.channels))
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
        f"Release: the film cut follows the part outline ({_length_mm(film):.1f} mm"
        + (f", stopping short of the edge mouths: {_length_mm(gaps):.1f} mm of it left for the blade" if gaps else "")
        + "); the FR4 cut "
        f"runs only across the {len(laminate.bridges)} bridges ({_length_mm(bridges):.1f} mm in all, "
        f"{design.fixtures.release.bridge_overlap_mm:g} mm past each side of a bridge), where the moat left FR4 to cut.",
        "",
    ]


def fabrication_text(laminate: Laminate, coupon: Coupon | None = None) -> str:
    """The fabrication sheet (``coupon``: the design's test coupon, if already built)."""
    design = laminate.design
    lines = [f"# Fabrication sheet: {design.name}", "", f"_{stamp_line(laminate.design)}_", "", "## Jobs, in order", ""]
    lines += job_table(laminate)
    lines += _order_notes(laminate) + _registration_notes(laminate) + [""] + coupon_section(laminate, coupon)
    if design.description:
        lines += [design.description.strip(), ""]
    lines += _layers_table(laminate) + _settings_table(laminate, coupon) + _compensation_notes(laminate)
    lines += steps(laminate) + ports_section(laminate)
    lines += ["", f"`cut/{VIEW_FILE}` holds every layer together, for viewing only."]
    return "\n".join(lines) + "\n"


def write_fabrication_sheet(laminate: Laminate, out: Path, coupon: Coupon | None = None) -> None:
    (out / "fabrication.md").write_text(fabrication_text(laminate, coupon), encoding="utf-8")
