"""The layer stack as data: materials, their laser settings, and the ordered layers.

The built-in ``thesis`` preset is the laminate of Adibnazari (2020), chapter 1: TPU pouch /
silicone adhesive / FR4 0.01 in / silicone adhesive / TPU pouch, with Table 1 as its laser
settings (Universal Laser Systems PLS6MW). Every value not in the thesis is a named assumption
with its source in the comment beside it (see docs/model.md §7).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Process = Literal["cut", "cut_bond", "bond", "mark"]
"""What the laser does along a path of one material: cut through, cut through and seal the two
TPU plies, seal the plies without cutting (internal bond), or mark the surface lightly."""

PROCESSES: tuple[Process, ...] = ("cut", "cut_bond", "bond", "mark")
BOND_PROCESSES: tuple[Process, ...] = ("bond", "cut_bond")
"""processes that weld the two plies of a pouch sheet, each along a band ``bond_width_mm`` wide"""

ReleaseProcess = Literal["film_cut", "bridge_cut"]
"""The two processes of the release cut through the bonded stack: the films along the part
outline, and the whole stack across each FR4 bridge."""

PathProcess = Literal["cut", "cut_bond", "bond", "mark", "film_cut", "bridge_cut"]
"""Any process a laser path is drawn with."""

LayerRole = Literal["pouch", "adhesive", "rigid"]


class Strict(BaseModel):
    """Base of every spec model: unknown keys are errors and values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class LaserSetting(Strict):
    """One row of a laser settings table (ULS drivers: percent power and speed, pulses per inch)."""

    power_pct: float = Field(gt=0, le=100, description="laser power, percent of maximum")
    speed_pct: float = Field(gt=0, le=100, description="head speed, percent of maximum")
    ppi: int = Field(gt=0, le=5000, description="pulses per inch")
    passes: int = Field(default=1, ge=1, le=20, description="number of passes")
    bond_width_mm: float | None = Field(
        default=None, gt=0, le=5,
        description="bond and cut_bond: width of the weld (the melted band centred on the path) this setting makes, mm",
    )
    source: str = Field(default="", description="where these values come from (a paper's table, an assumption, your own test)")
    thickness_mm: float | None = Field(
        default=None, gt=0, le=30,
        description="thickness of the sheet (all its plies) this setting was made for, mm: a layer of another thickness "
                    "gets a setting derived from it by the thickness rule (README, 'Laser settings that follow "
                    "thickness'); none: used as given at any thickness",
    )


# Weld width: an audit of laser welds on two-ply TPU measured 0.3-0.6 mm. Table 1's internal bond
# (60 % / 80 %) and cut-and-bond (80 % / 100 %) put the same energy per length into the film to
# within 7 % (power / speed 0.75 and 0.8), so both take one width, 0.5 mm, toward the wide end
# of the measured range: a weld wider than assumed closes channels, one narrower is caught by the
# leak test. Measure yours on a test strip and set ``bond_width_mm`` per process.
TPU_WELD_WIDTH_MM = 0.5
MEASURED_WELD_WIDTH_MM = (0.3, 0.6)

# Design-rule limits (checked by laminate.rules). None is in the thesis; each is an assumption to
# tune on scrap with the laser and films at hand.
# A cut region narrower than ~2.5 kerfs (docs/model.md §7: 0.1-0.15 mm) is one smeared slot, not a gap.
MIN_CUT_FEATURE_MM = 0.3
# Material left between two cuts: FR4 webs under ~2x the 0.254 mm sheet snap when the part is
# handled; TPU and adhesive webs that thin tear when the liner is peeled.
MIN_WEB_MM = 0.5
# Clear (unwelded) film between the edges of two neighbouring welds: under ~3 kerfs (0.1 mm) a
# registration error or the heat of the second weld fuses the two, re-melting and thinning the
# film between them. With the 0.5 mm welds above this is the old 0.8 mm between bond centre lines.
MIN_BOND_LAND_MM = 0.3
# Narrowest open passage of a channel (drawn width less one weld width, half from each wall):
# narrower passages are pinched shut by the heat-affected film either side.
MIN_CHANNEL_WIDTH_MM = 0.5
# Clear film between a weld and the melt of the release cut along the part edge: the land of any
# two welds plus 0.1 mm, as the stack sits on the pins for the release to within their 0.075 mm
# clearance (ALIGNMENT_HOLE_DIAMETER_MM in laminate.design.spec) and the release may land that far off.
RELEASE_CLEARANCE_MM = 0.4
# Material round an alignment hole, to the sheet edge or the moat: ~4 FR4 thicknesses keeps the
# pin from tearing through when the layers are pressed down on the pins.
HOLE_EDGE_MM = 1.0


class MaterialRules(Strict):
    """Manufacturing limits of a sheet material, mm (see laminate.rules for how each is measured)."""

    min_cut_feature_mm: float = Field(default=MIN_CUT_FEATURE_MM, gt=0, le=20,
                                      description="narrowest region the laser may cut out (slot, gap, hole), mm")
    min_web_mm: float = Field(default=MIN_WEB_MM, gt=0, le=20, description="narrowest material left between cuts in the part, mm")
    min_bond_land_mm: float = Field(default=MIN_BOND_LAND_MM, gt=0, le=20,
                                    description="pouch films: narrowest clear (unwelded) film between the edges of two "
                                                "neighbouring welds (pouches, channels, windows, holes), mm")
    min_channel_width_mm: float = Field(default=MIN_CHANNEL_WIDTH_MM, gt=0, le=20,
                                        description="pouch films: narrowest open channel passage (drawn width less the "
                                                    "weld width), mm")
    release_clearance_mm: float = Field(default=RELEASE_CLEARANCE_MM, ge=0, le=20,
                                        description="pouch films: clear film between any pouch or channel weld and the "
                                                    "melt of the release cut, mm")
    hole_edge_mm: float = Field(default=HOLE_EDGE_MM, gt=0, le=50,
                                description="material from an alignment hole to the sheet edge or the moat, mm")


LinerForm = Literal["single", "double"]
# The thesis names its adhesive (AR7876, Adhesive Research; ch. 1) but not the form it came in.
# Transfer adhesives sold for die- and laser-cut parts come double-lined (a release liner on each
# face): that is the assumption. Their liners are typically 2 mil (51 um) PET (assumption),
# counted in the focus height of the job that cuts the sheet.
LINER_FORM: LinerForm = "double"
LINER_THICKNESS_MM = 0.051


class Liner(Strict):
    """The release liner(s) an adhesive sheet comes on. The laser cuts through the adhesive and
    every liner (a through-cut: a kiss cut would leave the carrier liner without pin holes)."""

    form: LinerForm = Field(
        default=LINER_FORM,
        description="double: a liner on each face (cut face up as drawn); single: one liner (cut adhesive up from a "
                    "mirrored file, then turned over onto the stack adhesive down)",
    )
    thickness_mm: float = Field(default=LINER_THICKNESS_MM, gt=0, le=1, description="thickness of one liner, mm")

    @property
    def count(self) -> int:
        return 2 if self.form == "double" else 1

    @property
    def total_thickness_mm(self) -> float:
        return self.count * self.thickness_mm


class Material(Strict):
    """A sheet material: density, kerf, laser settings per process and its design-rule limits."""

    description: str = Field(default="", description="what the stock is, without its thickness (the sheet adds the layer's)")
    catalogue: str = Field(default="", description="the product or part number of the stock, as the sheet names it")
    catalogue_thickness_mm: float | None = Field(
        default=None, gt=0, le=30,
        description="thickness of one ply of the catalogue product, mm: the sheet names the product only for a layer "
                    "this thick",
    )
    density_kg_m3: float = Field(gt=0, description="density, kg/m^3")
    kerf_mm: float = Field(default=0.0, ge=0, le=2, description="laser kerf width, mm")
    laser: dict[Process, LaserSetting] = Field(
        description="laser settings of each process this material is worked with"
    )
    colour: str = Field(default="#888888", description="display colour (#rrggbb) in previews")
    rules: MaterialRules = Field(default_factory=MaterialRules, description="design-rule limits")
    liner: Liner | None = Field(
        default=None, description="adhesive sheets: the release liner(s) it comes on; default for an adhesive layer: "
                                  f"{LINER_FORM}-lined, {LINER_THICKNESS_MM:g} mm each",
    )

    def liner_of_adhesive(self) -> Liner:
        """The liner(s) of this material as an adhesive layer: its own, else the default."""
        return self.liner if self.liner is not None else Liner()

    def weld_width_mm(self, process: Process) -> float:
        """Width of the weld ``process`` makes in this material, mm: the setting's own
        ``bond_width_mm``, else the TPU assumption :data:`TPU_WELD_WIDTH_MM`."""
        setting = self.laser.get(process)
        if setting is not None and setting.bond_width_mm is not None:
            return setting.bond_width_mm
        return TPU_WELD_WIDTH_MM

    def setting_for(self, process: Process, thickness_mm: float) -> LaserSetting | None:
        """This material's setting for ``process`` on a sheet ``thickness_mm`` thick (all its
        plies), by the thickness rule (:func:`at_thickness`); None if it has no such setting."""
        setting = self.laser.get(process)
        return None if setting is None else at_thickness(setting, process, thickness_mm)

    def stock_name(self, ply_mm: float, plies: int = 1, key: str = "") -> str:
        """The stock to put on the bed, by its real thickness (``ply_mm`` a ply; ``key`` names a
        material without a description): the catalogue product only when ``ply_mm`` is its
        thickness (a part number of another thickness would be the wrong sheet)."""
        what = f"{self.description or key}, {ply_mm:g} mm" + (" a ply" if plies > 1 else "")
        ref = self.catalogue_thickness_mm
        if self.catalogue and ref is not None and math.isclose(ply_mm, ref, rel_tol=0.0, abs_tol=THICKNESS_TOL_MM):
            what += f" ({self.catalogue})"
        return what


class Layer(Strict):
    """One layer of the stack. Layers are listed top to bottom."""

    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$", description="layer name, used in file names")
    role: LayerRole = Field(description="pouch (two-ply TPU), adhesive, or rigid (the links)")
    material: str = Field(description="key into the material library")
    thickness_mm: float = Field(gt=0, le=10, description="thickness of one ply, mm")
    plies: int = Field(default=1, ge=1, le=4, description="number of plies (2 for a TPU pouch)")

    @property
    def total_thickness_mm(self) -> float:
        return self.thickness_mm * self.plies


# --- settings that follow thickness ----------------------------------------------------------
# Table 1 gives one setting per material at one thickness (FR4 0.01 in; the TPU and adhesive
# thicknesses are not given: the defaults below are assumptions). A layer of another thickness
# gets a setting derived from its material's by one rule per kind of process, each from the
# first-order model of CO2 laser work: the depth the beam melts or ablates grows with the energy
# it puts into each mm of path (power x passes / speed, at a fixed PPI). Every derived setting says
# so in its source and is to be calibrated on the coupon, which carries the layer at its thickness.
THICKNESS_TOL_MM = 1e-6
"""a layer this close to a setting's thickness (mm) is that thickness: its setting is kept as given"""
CUT_DEPTH_PER_PASS = 1.0
"""Through-cuts (cut, the release's cuts): one pass cuts at most this fraction of the thickness its
setting was made for, so passes = reference passes x thickness / (reference thickness x this),
rounded up, at the reference power, speed and PPI, and never fewer than the reference's (a setting
that cuts a sheet through cuts a thinner one through). The assumption: the depth cut per pass stays
the same pass after pass, as it does while the kerf stays open (a few passes)."""
WELD_ENERGY_EXPONENT = 1.0
"""Welds (bond, cut_bond): the energy per length scales as (thickness / reference)^this, by the
speed (speed x (reference / thickness)^this), and by the power instead where that speed would pass
100 %; the passes are kept, as a second pass re-melts a weld and widens it. The assumption: the melt
must reach through the ply in proportion to its thickness (1: heat crossing a thin film in the
pulse time), neither cutting through a bond nor stopping short of the interface."""
SETTING_STEP_PCT = 0.1
"""derived power and speed are rounded to this step, %: the resolution of the ULS and LightBurn fields"""
WELD_PROCESSES: tuple[PathProcess, ...] = ("bond", "cut_bond")
"""processes whose setting follows thickness by :data:`WELD_ENERGY_EXPONENT`; the marks do not follow
it (they score the surface) and every other process is a through-cut (:data:`CUT_DEPTH_PER_PASS`)"""
MAX_PASSES = 20
"""the most passes a setting takes (``LaserSetting.passes``)"""
CALIBRATE = "— calibrate on the coupon"
"""how every setting derived for a thickness ends its source"""


def _step(pct: float) -> float:
    return max(SETTING_STEP_PCT, round(round(pct / SETTING_STEP_PCT) * SETTING_STEP_PCT, 6))


def _origin(source: str) -> str:
    """A setting's source as the start of a derived one's (without a second 'derived from')."""
    return source.removeprefix(f"{DERIVED} ") or "the given setting"


def at_thickness(setting: LaserSetting, process: PathProcess, thickness_mm: float) -> LaserSetting:
    """``setting`` (made for ``setting.thickness_mm``) for a sheet ``thickness_mm`` thick, by the
    thickness rule of ``process`` (see :data:`CUT_DEPTH_PER_PASS`, :data:`WELD_ENERGY_EXPONENT`);
    unchanged for a mark, a setting of no stated thickness, or a sheet of its own thickness."""
    ref = setting.thickness_mm
    if ref is None or process == "mark" or math.isclose(thickness_mm, ref, rel_tol=0.0, abs_tol=THICKNESS_TOL_MM):
        return setting
    ratio = thickness_mm / ref
    power, speed, passes = setting.power_pct, setting.speed_pct, setting.passes
    if process in WELD_PROCESSES:
        speed = speed / ratio ** WELD_ENERGY_EXPONENT
        if speed > 100.0:  # as fast as the head goes: the rest of the energy off the power
            power, speed = power * 100.0 / speed, 100.0
        exponent = "" if WELD_ENERGY_EXPONENT == 1.0 else f"^{WELD_ENERGY_EXPONENT:g}"
        rule = f"speed × ({ref:g}/{thickness_mm:g}){exponent}" + (
            ", power where the speed would pass 100 %" if power != setting.power_pct else "")
    else:
        # less a hair, so float noise in an exact multiple of the reference adds no pass
        needed = max(setting.passes, math.ceil(setting.passes * ratio / CUT_DEPTH_PER_PASS - 1e-9))
        passes = min(needed, MAX_PASSES)
        speed = speed * passes / needed  # past MAX_PASSES: the same energy, slower
        rule = f"passes × {thickness_mm:g}/{ref:g} rounded up ({setting.passes} → {passes})"
    how = f"({ref:g} mm) for {thickness_mm:g} mm by {rule} {CALIBRATE}"
    # a setting from Table 1 stays marked as derived from it; an assumption stays an assumption
    from_table = setting.source.startswith((TABLE_1, DERIVED))
    source = f"{DERIVED} {_origin(setting.source)} {how}" if from_table else f"{setting.source or 'as given'} {how}"
    return setting.model_copy(update={
        "power_pct": _step(power), "speed_pct": _step(speed), "passes": passes, "thickness_mm": thickness_mm,
        "source": source,
    })


# FR4 0.01 in sheet (thesis ch. 1, McMaster 1331T59); density from docs/model.md §7.
FR4_THICKNESS_MM = 0.254
FR4_DENSITY_KG_M3 = 1850.0
# Kerf: docs/model.md §7 quotes 0.1-0.15 mm for thin FR4 and ~0.1 mm for TPU film on a CO2
# laser; measure with a test square and override per design.
FR4_KERF_MM = 0.12
TPU_KERF_MM = 0.10
ADHESIVE_KERF_MM = 0.10
# Stretchlon 200 thickness is not published; 38-51 um is typical of bagging film (docs/model.md §7).
TPU_PLY_THICKNESS_MM = 0.045
# Table 1's TPU rows work the pressed two-ply sheet: the thickness they are taken to be made for.
TPU_SHEET_MM = 2 * TPU_PLY_THICKNESS_MM
TPU_DENSITY_KG_M3 = 1150.0  # middle of the 1120-1210 kg/m^3 range for TPU film (docs/model.md §7)
# Silicone transfer adhesive (AR7876): about 25-50 um and ~1100 kg/m^3 (docs/model.md §7).
ADHESIVE_THICKNESS_MM = 0.05
ADHESIVE_DENSITY_KG_M3 = 1100.0
# Table 1 was made on this laser (thesis 1.1). The lens is not named: the PLS platforms ship with
# a 2.0 in focal-length lens as standard, which is the assumption.
TABLE_1_LASER = "Universal Laser Systems PLS6MW"
TABLE_1_LENS = "2.0 in focal-length lens (the PLS standard lens; the thesis names none: assumption)"
TABLE_1 = "thesis Table 1 (ULS PLS6MW)"
ASSUMED = "assumption, not in Table 1: tune on scrap"
DERIVED = "derived from"
# Light surface marks (sensor placement, port labels) are not in Table 1: a low-power vector
# pass that scores without cutting, to be tuned on scrap.
MARK_FR4 = LaserSetting(power_pct=10, speed_pct=50, ppi=500, source=ASSUMED)
MARK_TPU = LaserSetting(power_pct=15, speed_pct=100, ppi=500, source=ASSUMED)
# Fixture plates (cut once, left on the bed): 3 mm cast acrylic or MDF. Nothing in the thesis; a
# CO2 laser of the PLS's class cuts 3 mm acrylic at full power and a few percent speed, MDF a
# little slower. The fixture only needs holes cut through and a visible score line.
PLATE_THICKNESS_MM = 3.0
ACRYLIC_DENSITY_KG_M3 = 1180.0  # cast PMMA
ACRYLIC_KERF_MM = 0.2  # docs/model.md §7: 0.08-0.45 mm by material; ~0.2 mm is usual for 3 mm acrylic
MDF_DENSITY_KG_M3 = 750.0
MDF_KERF_MM = 0.25


def _plate(description: str, density: float, kerf: float, cut_speed_pct: float, mark_speed_pct: float, colour: str) -> Material:
    """A fixture plate material: cut at full power, scored at 20 % (assumptions, see above)."""
    return Material(
        description=description, density_kg_m3=density, kerf_mm=kerf, colour=colour,
        laser={
            "cut": LaserSetting(power_pct=100, speed_pct=cut_speed_pct, ppi=1000, source=ASSUMED,
                                thickness_mm=PLATE_THICKNESS_MM),
            "mark": LaserSetting(power_pct=20, speed_pct=mark_speed_pct, ppi=500, source=ASSUMED),
        },
    )


BUILTIN_MATERIALS: dict[str, Material] = {
    "fr4": Material(
        description="FR4 glass-epoxy sheet",
        catalogue="McMaster 1331T59, 0.01 in", catalogue_thickness_mm=FR4_THICKNESS_MM,
        density_kg_m3=FR4_DENSITY_KG_M3,
        kerf_mm=FR4_KERF_MM,
        laser={"cut": LaserSetting(power_pct=40, speed_pct=5, ppi=1000, source=TABLE_1, thickness_mm=FR4_THICKNESS_MM),
               "mark": MARK_FR4},
        colour="#c8b560",
    ),
    "silicone_adhesive": Material(
        description="pressure-sensitive silicone transfer adhesive",
        catalogue="Adhesive Research AR7876", catalogue_thickness_mm=ADHESIVE_THICKNESS_MM,
        density_kg_m3=ADHESIVE_DENSITY_KG_M3,
        kerf_mm=ADHESIVE_KERF_MM,
        laser={"cut": LaserSetting(power_pct=50, speed_pct=60, ppi=1000, source=TABLE_1, thickness_mm=ADHESIVE_THICKNESS_MM)},
        colour="#9ecae1",
        liner=Liner(),
    ),
    "tpu": Material(
        description="TPU film (two plies heat-pressed 120 s at 77 C)",
        catalogue="Stretchlon 200, FibreGlast", catalogue_thickness_mm=TPU_PLY_THICKNESS_MM,
        density_kg_m3=TPU_DENSITY_KG_M3,
        kerf_mm=TPU_KERF_MM,
        laser={
            "cut_bond": LaserSetting(power_pct=80, speed_pct=100, ppi=500, bond_width_mm=TPU_WELD_WIDTH_MM, source=TABLE_1,
                                     thickness_mm=TPU_SHEET_MM),
            "bond": LaserSetting(power_pct=60, speed_pct=80, ppi=500, bond_width_mm=TPU_WELD_WIDTH_MM, source=TABLE_1,
                                 thickness_mm=TPU_SHEET_MM),
            "mark": MARK_TPU,
        },
        colour="#e377c2",
    ),
    "acrylic": _plate("cast acrylic plate (fixture)", ACRYLIC_DENSITY_KG_M3, ACRYLIC_KERF_MM, 3.0, 60.0, "#a6d8f0"),
    "mdf": _plate("MDF plate (fixture)", MDF_DENSITY_KG_M3, MDF_KERF_MM, 2.5, 50.0, "#b08850"),
}

THESIS_LAYERS: tuple[Layer, ...] = (
    Layer(name="pouch_top", role="pouch", material="tpu", thickness_mm=TPU_PLY_THICKNESS_MM, plies=2),
    Layer(name="adhesive_top", role="adhesive", material="silicone_adhesive", thickness_mm=ADHESIVE_THICKNESS_MM),
    Layer(name="fr4", role="rigid", material="fr4", thickness_mm=FR4_THICKNESS_MM),
    Layer(name="adhesive_bottom", role="adhesive", material="silicone_adhesive", thickness_mm=ADHESIVE_THICKNESS_MM),
    Layer(name="pouch_bottom", role="pouch", material="tpu", thickness_mm=TPU_PLY_THICKNESS_MM, plies=2),
)

PRESETS: dict[str, tuple[Layer, ...]] = {"thesis": THESIS_LAYERS}


# --- the release cut ------------------------------------------------------------------------
# Table 1 has no row for cutting the bonded stack. Two processes, each from the Table 1 rows of
# what it goes through:
# - film_cut, along the whole part outline: there the moat has taken the FR4 and, with it, both
#   adhesive layers away, so the beam meets the two pouch sheets and, at most, the edge of the
#   adhesive, whose cut-out also ends on the outline (film / adhesive / film). Table 1's TPU
#   cut-and-bond (80 % / 100 % / 500 PPI) cuts through one two-ply sheet per pass, and its
#   adhesive row (50 % / 60 %) carries about the same energy per length (0.83 against 0.8):
#   so one such pass per pouch sheet, plus one for the adhesive edge. Each pass seals the ply
#   edges it cuts, as the cut-and-bond does, and leaves a weld as wide as one.
# - bridge_cut, only across each FR4 bridge: there the beam meets the whole stack (film,
#   adhesive, FR4, adhesive, film, ~0.53 mm). FR4's Table 1 cut (40 % / 5 % / 1000 PPI) goes
#   through the 0.254 mm FR4 in one pass; a second pass takes the films and adhesive round it.
#   That is the setting for the thesis stack; a stack of another thickness gets it by the
#   through-cut rule (CUT_DEPTH_PER_PASS), as its own layers do.
BRIDGE_CUT_PASSES = 2
ADHESIVE_EDGE_PASSES = 1
THESIS_STACK_MM = sum(layer.total_thickness_mm for layer in THESIS_LAYERS)
"""the thesis stack's thickness, mm (0.534): what the bridge cut's two passes are made for"""
THESIS_SKIN_MM = THESIS_STACK_MM - FR4_THICKNESS_MM
"""the films and adhesive round the thesis stack's FR4, mm (0.28)"""


def film_cut_setting(pouch_cut_bond: LaserSetting, pouch_sheets: int, has_adhesive: bool) -> LaserSetting:
    """The release film cut: the pouch sheets' cut-and-bond setting (already at their
    thickness), one pass per pouch sheet and one more for the adhesive edge (see the note above)."""
    passes = pouch_sheets + (ADHESIVE_EDGE_PASSES if has_adhesive else 0)
    return pouch_cut_bond.model_copy(update={
        "passes": min(passes, MAX_PASSES),
        "source": f"{DERIVED} {_origin(pouch_cut_bond.source)}: "
                  f"{passes} pass{'' if passes == 1 else 'es'}, one per pouch sheet"
                  + (" and one for the adhesive edge" if has_adhesive else "") + " (assumption)",
    })


def bridge_cut_setting(rigid_cut: LaserSetting, stack_mm: float) -> LaserSetting:
    """The release cut across the bridges of a stack ``stack_mm`` thick: the rigid layer's cut
    with a pass more for the films and adhesive round it, made for the rigid layer's thickness
    between the thesis films (see the note above), and from there by the thickness rule."""
    made_for = None if rigid_cut.thickness_mm is None else rigid_cut.thickness_mm + THESIS_SKIN_MM
    bridge = rigid_cut.model_copy(update={
        "passes": min(rigid_cut.passes + BRIDGE_CUT_PASSES - 1, MAX_PASSES),
        "thickness_mm": made_for,
        "source": f"{DERIVED} {_origin(rigid_cut.source)}: a second pass for the films and adhesive (assumption)",
    })
    return at_thickness(bridge, "bridge_cut", stack_mm)
