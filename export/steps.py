"""The fabrication sheet's steps, from a blank plate to a released, plumbed and leak-tested laminate
(thesis chapter 1): fixture, sheets, stack, release, the mouths opened by hand, sensors, tubes and
the leak test. Each step follows from the design's data: the liner form of each adhesive (which
liner comes off when, which side is up), the port style, the sensor faces, the release's gaps at
the edge mouths. Values the thesis does not give are named assumptions below.
"""

from __future__ import annotations

import math

from shapely.geometry import LineString

from export.bed import BACKING_OF_ROLE, CARD, PAPER
from export.files import FIXTURE_FILE, RELEASE_FILE, cut_files
from export.ports_sheet import barb_step
from laminate.design.release_settings import release_weld_width_mm
from laminate.design.stack import Layer
from laminate.design.welds import bond_weld_mm
from laminate.layout.layers.assemble import edge_mouths
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate
from laminate.layout.layers.registration import BARB_STEM_CLEARANCE_MM, FIXTURE_LAYER
from laminate.layout.layers.release import film_cut_gaps

# Thesis 1.1: the two TPU plies are weakly bonded in a heat press before the laser bonds them.
HEAT_PRESS = "77 C for 120 s (HobbyLite heat press, thesis 1.1)"
# 1/8 in dowel pins come in these lengths (in). Each is pushed through the plate from above until
# it stands on the bed, so it stands its length less the plate proud: at least PIN_PROUD_MM, to
# hold the stack and its backing (~0.6 mm) without the laser head touching it (assumption).
PIN_LENGTHS_IN = (3 / 16, 1 / 4, 5 / 16, 3 / 8, 1 / 2)
PIN_PROUD_MM = 1.5
MM_PER_IN = 25.4
BLADE = "a new No. 11 scalpel blade"
# The tubes are sealed into their mouths (or onto their barbs) with a silicone adhesive that bonds
# silicone tube: Smooth-On Sil-Poxy (assumption; the thesis names none). Its datasheet cures in
# minutes; TUBE_CURE_MIN leaves margin for a thin bead between the plies before any pressure.
TUBE_ADHESIVE = "Sil-Poxy (Smooth-On) silicone adhesive"
TUBE_CURE_MIN = 60
# Flow check when a mouth is opened: a small syringe pushes a few kPa, far below the rating.
FLOW_CHECK = "a 10 mL syringe"
# Leak test: each pouch held at this fraction of its rated pressure, below the rating so a sound
# pouch is not strained past use, high enough that a weak weld opens (assumption).
LEAK_TEST_FRACTION = 0.8
LEAK_HOLD_S = 60
LEAK_DROP_PCT = 10


def pin_length_in(plate_mm: float) -> float:
    """The shortest stock 1/8 in pin that stands ``PIN_PROUD_MM`` proud of a plate this thick, in."""
    return next((n for n in PIN_LENGTHS_IN if n * MM_PER_IN - plate_mm >= PIN_PROUD_MM), PIN_LENGTHS_IN[-1])


def _inches(value: float) -> str:
    sixteenths = round(value * 16)
    return f"{sixteenths // math.gcd(sixteenths, 16)}/{16 // math.gcd(sixteenths, 16)} in"


def _fixture(laminate: Laminate, n_sheet_jobs: tuple[int, int]) -> str:
    plate = laminate.design.fixtures.plate
    length = pin_length_in(plate.thickness_mm)
    proud = length * MM_PER_IN - plate.thickness_mm
    stems = [p for p in laminate.paths_of(FIXTURE_LAYER) if p.kind == "stem"]
    first, last = n_sheet_jobs
    return (
        f"**Fixture** (once per bed set-up). Tape a {plate.thickness_mm:g} mm {plate.material} blank to the bed at its corners, "
        f"cut `cut/{FIXTURE_FILE}` and leave the plate there: every later job lies on it. "
        + (f"It also cuts a clearance hole under each bottom barb stem ({len(stems)}). " if stems else "")
        + f"Push {len(laminate.holes)} dowel pins, 1/8 in by {_inches(length)} ({length * MM_PER_IN:.2f} mm) long, into its pin "
        f"holes from above until each stands on the bed: they stand {proud:.2f} mm proud of the plate. Pull them out (pliers) "
        f"for the sheet jobs ({first}-{last}), which need no registration: each cuts its own alignment holes."
    )


def _pouch_sheets(laminate: Laminate) -> str:
    return (
        f"**Pouch sheets.**{barb_step(laminate)} For each pouch layer, heat-press two TPU plies together at {HEAT_PRESS}. "
        f"Lay the pair on {PAPER.what} over the plate, tape its corners (job table), and cut it with its file: the green "
        "`bond` paths seal each pouch and its channel, the blue `cut_bond` paths cut the sheet, the alignment holes and the "
        "sensor windows while sealing their edges. Weed: lift the sheet out of the stock and push out each window's and hole's "
        "cut-out; nothing else comes out."
    )


def _rigid(laminate: Laminate) -> str:
    gaps = ", ".join(f"{j.name}: {j.spec.gap_mm:g} mm" for j in laminate.linkage.joints)
    return (
        f"**Rigid sheet.** Cut the FR4 with its file, on {CARD.what} over the plate (it keeps the beam off the plate's pin-hole "
        f"walls). Weed: pick every cut-out of the moat and the gaps ({gaps}) out with tweezers and hold the sheet to the light: "
        "every gap must be clear through. Each link stays held to the frame by its bridges."
    )


def _adhesive(laminate: Laminate) -> str:
    design = laminate.design
    forms: dict[str, list[str]] = {}
    for layer in (s for s in design.layers if s.role == "adhesive"):
        forms.setdefault(design.material_of(layer).liner_of_adhesive().form, []).append(f"`{layer.name}`")
    how = {
        "double": "double-lined: cut each between its two liners, face up as drawn",
        "single": "single-lined: each file is mirrored (`_mirrored`, the layer seen from below); lay each liner down, "
                  "adhesive up (never adhesive down on the paper: it would stick)",
    }
    texts = [f"{' and '.join(names)} {'is' if len(names) == 1 else 'are'} {how[form]}" for form, names in forms.items()]
    bottom = [s.name for s in design.layers if s.role == "adhesive" and _face(laminate, s) == "bottom"]
    windows = sum(1 for (_, face) in laminate.sensor_pads if face == "bottom")
    keep = (f" Keep the cut-out of each bottom sensor window ({windows}) of `{bottom[0]}` on its liner(s): the bottom windows "
            "hold no adhesive (nothing sticky may face the plate), and these patches bond the bottom sensors."
            if bottom and windows else "")
    return (
        f"**Adhesive sheets.** {'; '.join(texts)}. Each is a through-cut: Table 1's adhesive setting cuts the adhesive and its "
        "liner(s), so every alignment hole goes through (a kiss cut would leave the carrier liner without pin holes). Weed: "
        f"push out every cut-out with its liner(s): the moat, the gaps, every pouch's inflating region and the tube zone at "
        f"each port (so both plies are free round each tube).{keep}"
    )


def _face(laminate: Laminate, layer: Layer) -> str:
    names = [s.name for s in laminate.layers]
    rigid = [s.role for s in laminate.layers].index("rigid")
    return "top" if names.index(layer.name) < rigid else "bottom"


def _laying(laminate: Laminate, layer: Layer) -> str:
    """How one layer goes onto the pins."""
    if layer.role != "adhesive":
        return f"`{layer.name}` face up as cut"
    liner = laminate.design.material_of(layer).liner_of_adhesive()
    if liner.form == "double":
        return (f"`{layer.name}`: peel its lower liner, lay it adhesive down, face up as cut; peel its upper liner just "
                "before the next layer")
    return (f"`{layer.name}`: turn it over left to right, adhesive down, liner up (only so does it go onto all four pins); "
            "peel its liner just before the next layer")


def _stack(laminate: Laminate) -> str:
    design = laminate.design
    stems = [p for p in laminate.paths_of(FIXTURE_LAYER) if p.kind == "stem"]
    paper = (f"Lay {BACKING_OF_ROLE['release'].what} on the plate and press it down over the pins so each pierces it"
             + (f"; cut a cross in it over each stem clearance hole ({len(stems)})" if stems else "") + ".")
    if design.ports.style == "edge":
        after = "Nothing goes in the mouths yet: they are opened after the release."
    else:
        after = ("The top face's barb stems stand up; the bottom face's stand down into the plate's clearance holes "
                 f"({design.ports.barb_od_mm + BARB_STEM_CLEARANCE_MM:g} mm, through the plate: stems up to "
                 f"{design.fixtures.plate.thickness_mm + PAPER.thickness_mm:g} mm long leave the stack flat).")
    windows = any(face == "bottom" for (_, face) in laminate.sensor_pads)
    bare = " The bottom windows hold no adhesive, so nothing sticky touches the paper." if windows else ""
    return (
        f"**Stack on the fixture's pins**, in the laser: push the pins back in. {paper} From the bottom, each onto all four "
        "pins (a flipped or turned sheet will not go on) and rolled down firmly: "
        + "; ".join(_laying(laminate, layer) for layer in reversed(design.layers)) + f". {after}{bare}"
    )


def _gap_words(gaps: list[LineString]) -> str:
    return "; ".join(f"({g.coords[0][0]:.2f}, {g.coords[0][1]:.2f}) to ({g.coords[-1][0]:.2f}, {g.coords[-1][1]:.2f}) mm, "
                     f"{g.length:.2f} mm" for g in gaps)


def _gaps(laminate: Laminate) -> list[LineString]:
    outline = laminate.linkage.outline
    return film_cut_gaps(laminate.design, outline, edge_mouths(outline, laminate.channels))


def _release(laminate: Laminate) -> str:
    gaps = _gaps(laminate)
    text = (f"**Release.** Without moving the stack, run `cut/{RELEASE_FILE}`: the yellow film cut along the part outline, "
            f"then the orange cut across each of the {len(laminate.bridges)} bridges (it may mark the plate through the paper "
            "under each bridge, far from the pin holes: harmless).")
    if not gaps:
        return text + " Lift the part out: it is one body; the frame stays on the pins."
    return text + (
        f" The film cut seals what it cuts, so it stops short of the edge mouths: it leaves {len(gaps)} "
        f"{'gap' if len(gaps) == 1 else 'gaps'} in the part edge ({_gap_words(gaps)}), where both pouch sheets still join "
        "the part to the frame. These film tabs are cut by hand "
        "in the next step; leave the stack on the pins."
    )


def _mouths(laminate: Laminate) -> str:
    design = laminate.design
    ports = design.ports
    weld = bond_weld_mm(design)
    melt = release_weld_width_mm(design)
    clear = design.fixtures.release.mouth_clearance_mm
    reach = weld / 2.0 + clear + melt / 2.0
    return (
        f"**Open the mouths.** With the stack still on the pins, cut across each film tab with {BLADE} along the part edge "
        "(the FR4's edge, which the film cut follows either side), from the end of the film cut to the start of the next, "
        "through both pouch sheets (all four plies; the FR4 and the adhesive there were cut in their own jobs). This cut does "
        f"not seal: it crosses each mouth's two side welds square and leaves the mouth open between them. Each gap ends "
        f"{reach:.2f} mm beyond the nearest mouth's weld centre line ({clear:g} mm of clear film past the weld's edge, "
        f"`fixtures.release.mouth_clearance_mm`, then half the {melt:g} mm melt); the weld that closed each mouth lies "
        f"{ports.mouth_past_mm:g} mm outside the edge and comes away with the frame. Lift the part out: it is now one body; "
        "the frame stays on the pins. Flow check, one mouth at a time: part its plies at the cut edge with the tube's end "
        f"(the heat press tacked them) and slide the {ports.tube} in dry, {ports.mouth_depth_mm:g} mm; push air gently with "
        f"{FLOW_CHECK} on the tube (or run the pump at its lowest pressure): that joint's pouch (see *Ports*) must inflate, "
        "and empty when you let go. If it does not: look at the mouth under a loupe and re-cut on the edge where the blade "
        "missed a ply; part the plies with a needle's tip 1-2 mm in; if the pouch still does not fill, its mouth or channel "
        "is welded shut and cannot be opened from outside: cut the coupon's channel ladder and test pouch, and lower the "
        "bond setting or widen `channels.width_mm` before the next build."
    )


def _sensors(laminate: Laminate) -> str:
    pads = laminate.sensor_pads
    if not pads:
        return "**Sensors.** None: `sensor.faces` is empty in this design, so no window was cut and none is bonded."
    leads = ", ".join(f"{joint}: toward `{laminate.layouts[joint].joint.parent}`"
                      for joint in dict.fromkeys(joint for joint, _ in sorted(pads)))
    bottom = [s for s in laminate.layers if s.role == "adhesive" and _face(laminate, s) == "bottom"]
    single = bool(bottom) and laminate.design.material_of(bottom[0]).liner_of_adhesive().form == "single"
    how = ("turn it over, adhesive down, press it into the window and peel its liner" if single
           else "peel one liner, press it into the window adhesive down and peel the other")
    patch = (f" In each bottom window, which holds no adhesive, first bond its saved adhesive cut-out (step 4) on the FR4: "
             f"{how}." if any(face == "bottom" for (_, face) in pads) else "")
    away = "the mouths" if laminate.design.ports.style == "edge" else "the ports"
    return (
        f"**Sensors.** Bond one liquid-metal sensor in each window ({len(pads)} in all), across the gap, on the mark of the "
        f"rigid layer seen through it, on the adhesive exposed there.{patch} Lay each with its trace across the gap and its "
        f"leads off the pad where the triangle marked on the FR4 inside the pad points, the side of the joint's parent link "
        f"({leads}), then run them along that link, away from the gap "
        f"(where they would flex) and from {away}, and tape them down."
    )


def _tubes(laminate: Laminate) -> str:
    ports = laminate.design.ports
    n = len(laminate.channels)
    if ports.style == "edge":
        fit = (f"Withdraw each tube in turn, put a thin bead of {TUBE_ADHESIVE} round its last {ports.mouth_depth_mm:g} mm, "
               "slide it back into its mouth between the plies and press the plies round it")
    else:
        fit = f"Push a {ports.tube} over each of the {n} barb stems and run a bead of {TUBE_ADHESIVE} round its foot"
    return (f"**Tubes.** {fit} (see *Ports* below, in order along the edge; {n} in all). Let it cure {TUBE_CURE_MIN} min at "
            "room temperature before any pressure.")


def _leak_test(laminate: Laminate) -> str:
    design = laminate.design
    ratings = [j.rated_pressure_kpa if j.rated_pressure_kpa is not None else design.rated_pressure_kpa for j in design.joints]
    rated = min(ratings)
    return (
        f"**Leak test.** One pouch at a time, bring it to {LEAK_TEST_FRACTION * rated:.0f} kPa "
        f"({LEAK_TEST_FRACTION * 100:.0f} % of the lowest rated pressure, {rated:g} kPa, so no sound pouch is strained past "
        "use), close the line and hold "
        f"{LEAK_HOLD_S} s: the gauge must not fall by more than {LEAK_DROP_PCT} %. Brush soapy water over a pouch that loses "
        "pressure to find the leak: at a tube, reseal it and cure again; at a weld, that pouch cannot be mended."
    )


def steps(laminate: Laminate) -> list[str]:
    """The numbered steps as Markdown lines."""
    sheet_jobs = [order for order, f in enumerate((f for f in cut_files(laminate) if f.layer is not None), start=1)
                  if f.layer not in (FIXTURE_LAYER, RELEASE_LAYER)]
    body = [_fixture(laminate, (min(sheet_jobs), max(sheet_jobs))), _pouch_sheets(laminate), _rigid(laminate),
            _adhesive(laminate), _stack(laminate), _release(laminate)]
    if _gaps(laminate):
        body.append(_mouths(laminate))
    body += [_sensors(laminate), _tubes(laminate), _leak_test(laminate)]
    return ["## Steps", "", *(f"{i}. {text}" for i, text in enumerate(body, start=1)), ""]
