"""Joint physics from pouch geometry: angle limits, torque curves, lumped parameters, inverse design.

The model is model.md section 6: Niiyama's pouch (Soft Robotics 2015: inextensible film, flat
length ``l``, width ``D``, inflation half-angle ``t`` from 0 flat to pi/2 round) whose bonded ends
are carried by the two links of a rotary joint, the pouch a straight chord between them. Two joint
kinematics: a pin hinge and an arc flexure over the gap. Everything inside is SI (m, Pa, rad, N m,
m^3); the spec's mm, kPa and degrees are converted at the boundary (:func:`joint_geometry`).

Conventions (project-wide): a positive joint angle bends the child link toward the TOP face, which
is what inflating the top pouch (pouch 0) does; the bottom pouch (pouch 1) drives negative angles.
Every per-pouch function here works in that pouch's own frame: ``phi >= 0`` is the bend toward the
pouch's face (the pouch on the concave side), so the joint angle is ``+phi`` for the top pouch and
``-phi`` for the bottom one.

Hinge axis (the model's ``h``, :data:`DEFAULT_HINGE_AXIS`). The FR4 is cut right through at the
gap; the only things bridging it are the two pouch layers (transfer adhesive carries no load). The
films are inextensible in tension and buckle freely in compression, so when the joint bends toward
one face the film on the *other* face is the tension member the links turn about. The default
``"opposite_pouch"`` therefore puts the hinge axis at the mid-plane of the opposite pouch layer and
``h`` is the distance between the two pouch layers' mid-planes (the same for both sides, whatever
the stack). This is also the only choice consistent with the model itself: with the axis anywhere
else, the opposite (convex-side) pouch would have to stretch (``c2 > l``) for the joint to move at
all. ``"rigid_midplane"`` (axis at the mid-plane of the rigid layer, ``h`` = half the rigid layer
plus the layers up to the pouch plus half the pouch layer) is kept as a named alternative; it gives
half the offset for the thesis stack, so more stroke and less torque near flat. The pouch plane is
the mid-plane of its pouch layer: the two plies are sealed together at the bonded ends, so that is
where the tension acts. The gap-collision limit uses the same ``h`` (the solid laminate at the gap
edge reaches up to about the pouch plane), as model.md does.

Lumped parameters (:func:`lumped_parameters`) are what the simulators take: identified values from
the spec where given, else geometry (work-equivalent stiffness, angle limits) and Table 2's damping.
Inverse design (:func:`propose_joint`) searches pouch length, width and gap for an angle range and
a torque within the room available, and analyses its (rounded) proposal forward.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal, Sequence

from scipy.optimize import brentq

from laminate.spec import Design, JointBase, JointModel, Pouch
from laminate.stack import Layer

# --- units ------------------------------------------------------------------------------------

PA_PER_PSI = 6894.757293168361
"""pascal per psi (exact: 1 lbf/in^2)."""
PA_PER_KPA = 1e3
M_PER_MM = 1e-3
NMM_PER_NM = 1e3

# --- named model constants --------------------------------------------------------------------

MAX_CONTRACTION = 1.0 - 2.0 / math.pi
"""Largest contraction of an ideal pouch (fully round, ``t = pi/2``): 36.3 % (Niiyama 2015)."""

FOLD_FLAT_RAD = math.pi
"""The fold-flat ceiling: the links lie face to face (the thesis's "theoretical 180 degrees")."""

FLAT_CLAMP_CONTRACTION = 0.01
"""The ideal tension ``P D l cos(t)/t`` is infinite at the flat pouch (``t -> 0``). Film stretch,
the finite seals and the slack a laminated pouch always has mean a real pouch never pulls as if
flatter than a small contraction, so the tension is clamped (as model.md asks) at its value at
1 % contraction: ``t >= 0.245 rad``, ``F <= 3.95 P D l``. At the flat joint the moment arm is
only ``h``, so the clamped torque rises over the first degrees as the chord tilts (the arm grows
by ``l/2 sin(phi/2)``) before it falls to zero at the stroke limit. Blocked torques depend on this
choice; angle limits and the lumped stiffness (work-equivalent, see
:func:`stiffness_coefficient_m3`) do not."""

DEFAULT_DAMPING_NMS_PER_RAD_PSI = 1e-4
"""Pressure-to-damping when a joint has none identified: Table 2 of the thesis (``c_b0``, ``c_b1``,
N m s/psi as printed, per radian per second). Damping has no geometric model here."""

HingeAxis = Literal["opposite_pouch", "rigid_midplane"]
DEFAULT_HINGE_AXIS: HingeAxis = "opposite_pouch"
"""Where the hinge axis sits in the stack; see the module docstring for why."""

Side = Literal["top", "bottom"]
LimitName = Literal["stroke", "collision", "fold_flat"]
Source = Literal["identified", "geometry", "default"]


def _sinc(x: float) -> float:
    """sin(x)/x, exact at 0."""
    return 1.0 - x * x / 6.0 if abs(x) < 1e-4 else math.sin(x) / x


def _dsinc(x: float) -> float:
    """d/dx of sin(x)/x."""
    return -x / 3.0 if abs(x) < 1e-4 else (x * math.cos(x) - math.sin(x)) / (x * x)


# --- the pouch (Niiyama 2015) -----------------------------------------------------------------


def pouch_chord_m(length_m: float, half_angle_rad: float) -> float:
    """Chord of an inflated pouch, ``L(t) = l sin(t)/t``, m."""
    return length_m * _sinc(half_angle_rad)


def pouch_volume_m3(length_m: float, width_m: float, half_angle_rad: float) -> float:
    """Inflated volume ``V(t) = D l^2 (t - sin t cos t) / (2 t^2)``, m^3."""
    t = half_angle_rad
    if t < 1e-4:  # t - sin t cos t = 2t^3/3 - 2t^5/15 + ...
        return width_m * length_m**2 * (t / 3.0 - t**3 / 15.0)
    return width_m * length_m**2 * (t - math.sin(t) * math.cos(t)) / (2.0 * t * t)


def pouch_tension_n(pressure_pa: float, length_m: float, width_m: float, half_angle_rad: float) -> float:
    """Ideal pouch tension by virtual work, ``F = P D l cos(t)/t``, N (infinite at ``t = 0``)."""
    t = half_angle_rad
    if t <= 0.0:
        return math.inf
    return pressure_pa * width_m * length_m * math.cos(t) / t


def half_angle_for_ratio(chord_ratio: float) -> float:
    """The half-angle ``t`` in [0, pi/2] at which ``sin(t)/t`` equals ``chord_ratio``, rad.

    Ratios at or above 1 give 0 (flat); at or below ``2/pi`` give pi/2 (round: the pouch can
    contract no further and goes slack).
    """
    if chord_ratio >= 1.0:
        return 0.0
    if chord_ratio <= 2.0 / math.pi:
        return math.pi / 2.0
    return brentq(lambda t: _sinc(t) - chord_ratio, 0.0, math.pi / 2.0, xtol=1e-15, rtol=1e-13)


# --- one pouch on its joint -------------------------------------------------------------------


@dataclass(frozen=True)
class PouchGeometry:
    """One pouch of a joint, in its own frame (``phi >= 0`` bends toward its face). SI units."""

    length_m: float
    """flat interior length across the gap (the model's ``l``, Niiyama's ``L0``), m"""
    width_m: float
    """interior width along the joint axis (Niiyama's ``D``), m"""
    gap_m: float
    """gap between the rigid links (``g``), m"""
    offset_m: float
    """pouch plane offset from the hinge axis (``h``), m"""
    model: JointModel = "pin_hinge"

    def __post_init__(self) -> None:
        if min(self.length_m, self.width_m, self.gap_m) <= 0 or self.offset_m < 0:
            raise ValueError(f"pouch geometry needs positive sizes and offset >= 0: {self}")
        if self.length_m <= self.gap_m:
            raise ValueError(
                f"pouch length {self.length_m * 1e3:g} mm must exceed the gap {self.gap_m * 1e3:g} mm: "
                "the pouch's ends are bonded to the links on either side"
            )


def joint_chord_m(pouch: PouchGeometry, phi_rad: float) -> float:
    """Distance between the pouch's bonded ends at bend ``phi`` toward its face, m.

    pin hinge:   ``l cos(phi/2) - 2h sin(phi/2)``
    arc flexure: ``2 (g/phi - h) sin(phi/2) + (l - g) cos(phi/2)`` (the gap bends as a circular arc
    of length ``g`` on the hinge plane; ``2 (g/phi) sin(phi/2)`` is written ``g sinc(phi/2)``).
    """
    l, g, h, half = pouch.length_m, pouch.gap_m, pouch.offset_m, phi_rad / 2.0
    if pouch.model == "pin_hinge":
        return l * math.cos(half) - 2.0 * h * math.sin(half)
    return g * _sinc(half) - 2.0 * h * math.sin(half) + (l - g) * math.cos(half)


def moment_arm_m(pouch: PouchGeometry, phi_rad: float) -> float:
    """``r = -dc/dphi``: the moment arm of the pouch tension about the joint, m (``r(0) = h``)."""
    l, g, h, half = pouch.length_m, pouch.gap_m, pouch.offset_m, phi_rad / 2.0
    if pouch.model == "pin_hinge":
        return 0.5 * l * math.sin(half) + h * math.cos(half)
    return -0.5 * g * _dsinc(half) + h * math.cos(half) + 0.5 * (l - g) * math.sin(half)


def half_angle_at(pouch: PouchGeometry, phi_rad: float) -> float:
    """The pouch's inflation half-angle ``t`` when the joint is bent by ``phi``, rad."""
    return half_angle_for_ratio(joint_chord_m(pouch, phi_rad) / pouch.length_m)


def volume_at_m3(pouch: PouchGeometry, phi_rad: float) -> float:
    """The pouch's volume when the joint is bent by ``phi``, m^3 (constant past the stroke)."""
    return pouch_volume_m3(pouch.length_m, pouch.width_m, half_angle_at(pouch, phi_rad))


FLAT_CLAMP_HALF_ANGLE_RAD = half_angle_for_ratio(1.0 - FLAT_CLAMP_CONTRACTION)
"""The smallest half-angle the tension is evaluated at (see :data:`FLAT_CLAMP_CONTRACTION`), rad."""


def pouch_torque_nm(pouch: PouchGeometry, pressure_pa: float, phi_rad: float, clamp: bool = True) -> float:
    """Static torque of one pouch at gauge pressure ``P`` and bend ``phi`` toward its face, N m.

    By virtual work ``tau = P dV/dphi = F(P, t) r(phi)``; zero once the pouch is round (past the
    stroke limit it goes slack). With ``clamp`` the tension is evaluated no flatter than
    :data:`FLAT_CLAMP_HALF_ANGLE_RAD`, where the ideal model is singular; ``clamp=False`` gives
    the ideal (infinite at ``phi = 0`` when ``h > 0``).

    ``phi`` must be in [0, pi]: on the other side of flat this pouch is the tension film the hinge
    turns about and does no work in this model.
    """
    if not 0.0 <= phi_rad <= math.pi + 1e-12:
        raise ValueError(f"bend angle {phi_rad} rad is outside [0, pi] (a pouch works on its own side)")
    t = half_angle_at(pouch, phi_rad)
    if t >= math.pi / 2.0:
        return 0.0
    if clamp:
        t = max(t, FLAT_CLAMP_HALF_ANGLE_RAD)
    return pouch_tension_n(pressure_pa, pouch.length_m, pouch.width_m, t) * moment_arm_m(pouch, phi_rad)


def torque_per_pascal_m3(pouch: PouchGeometry, phi_rad: float) -> float:
    """``tau / P`` (clamped), m^3 = N m/Pa: the torque is linear in pressure."""
    return pouch_torque_nm(pouch, 1.0, phi_rad)


# --- angle limits -----------------------------------------------------------------------------


@dataclass(frozen=True)
class AngleLimits:
    """The three angle limits of one side and the one that binds, rad (``inf``: never reached)."""

    stroke_rad: float
    """where the pouch is fully round: chord ``2 l / pi``"""
    collision_rad: float
    """where the links meet across the gap at the pouch plane"""
    fold_flat_rad: float
    """the ceiling, pi"""

    @property
    def limit_rad(self) -> float:
        return min(self.stroke_rad, self.collision_rad, self.fold_flat_rad)

    @property
    def binding(self) -> LimitName:
        """The limit that binds (ties go to the first of stroke, collision, fold_flat)."""
        values: dict[LimitName, float] = {
            "stroke": self.stroke_rad, "collision": self.collision_rad, "fold_flat": self.fold_flat_rad,
        }
        return min(values, key=lambda k: values[k])


def stroke_limit_rad(pouch: PouchGeometry) -> float:
    """Bend at which the chord reaches ``2 l / pi`` (the pouch is round), rad; ``inf`` if beyond pi."""
    target = 2.0 * pouch.length_m / math.pi
    if joint_chord_m(pouch, math.pi) >= target:
        return math.inf
    # the chord falls monotonically on [0, pi] (r > 0 for both models)
    return brentq(lambda p: joint_chord_m(pouch, p) - target, 0.0, math.pi, xtol=1e-13)


def collision_limit_rad(pouch: PouchGeometry) -> float:
    """Bend at which the gap closes at the pouch plane, rad: pin ``2 atan(g / 2h)``, arc ``g / h``."""
    g, h = pouch.gap_m, pouch.offset_m
    if pouch.model == "pin_hinge":
        return 2.0 * math.atan2(g, 2.0 * h)
    return g / h if h > 0 else math.inf


def angle_limits(pouch: PouchGeometry) -> AngleLimits:
    """Stroke, collision and fold-flat limits of one side."""
    return AngleLimits(stroke_limit_rad(pouch), collision_limit_rad(pouch), FOLD_FLAT_RAD)


# --- lumped stiffness and blocked torque ------------------------------------------------------


def stiffness_coefficient_m3(pouch: PouchGeometry, rest_rad: float | None = None) -> float:
    """Geometric pressure-to-stiffness ``c`` of model.md (2), ``k = c P``, in N m/(rad Pa) = m^3.

    The lumped model makes the pouch a linear spring ``c P (theta_rest - phi)``. The ideal torque
    is singular at the flat pouch, so there is no tangent to take at ``phi = 0``; instead ``c`` is
    the *work-equivalent* linearisation: the linear spring that does the same work over
    ``[0, theta_rest]`` as the pouch, ``c theta_rest^2 / 2 = V(theta_rest)`` (since
    ``tau = P dV/dphi``). It is exact in energy and independent of the flat clamp.
    ``rest_rad`` defaults to the side's binding angle limit.
    """
    rest = angle_limits(pouch).limit_rad if rest_rad is None else rest_rad
    return 2.0 * volume_at_m3(pouch, rest) / (rest * rest)


def blocked_torque_nm(pouch: PouchGeometry, pressure_pa: float) -> float:
    """Torque at the flat joint (``phi = 0``) with the flat clamp, N m: ``F_clamp h``."""
    return pouch_torque_nm(pouch, pressure_pa, 0.0)


# --- from the design --------------------------------------------------------------------------


def _pouch_layer_indices(layers: tuple[Layer, ...]) -> tuple[int, int, int]:
    """(top pouch, rigid, bottom pouch) indices: the pouch layers nearest the rigid layer."""
    rigid = next(i for i, layer in enumerate(layers) if layer.role == "rigid")
    top = max(i for i in range(rigid) if layers[i].role == "pouch")
    bottom = min(i for i in range(rigid + 1, len(layers)) if layers[i].role == "pouch")
    return top, rigid, bottom


def pouch_offsets_m(layers: tuple[Layer, ...], axis: HingeAxis = DEFAULT_HINGE_AXIS) -> tuple[float, float]:
    """Offsets ``h`` of the top and bottom pouch planes from the hinge axis, m.

    Layers are top to bottom; a pouch plane is its layer's mid-plane. ``opposite_pouch``: the
    distance between the two pouch mid-planes (both sides). ``rigid_midplane``: from the rigid
    layer's mid-plane to each pouch mid-plane. If a face has several pouch layers, the one nearest
    the rigid layer is the pouch.
    """
    top, rigid, bottom = _pouch_layer_indices(layers)
    t = [layer.total_thickness_mm * M_PER_MM for layer in layers]
    if axis == "opposite_pouch":
        h = t[top] / 2.0 + sum(t[top + 1 : bottom]) + t[bottom] / 2.0
        return h, h
    if axis == "rigid_midplane":
        h_top = t[rigid] / 2.0 + sum(t[top + 1 : rigid]) + t[top] / 2.0
        h_bottom = t[rigid] / 2.0 + sum(t[rigid + 1 : bottom]) + t[bottom] / 2.0
        return h_top, h_bottom
    raise ValueError(f"unknown hinge axis {axis!r}")


@dataclass(frozen=True)
class JointGeometry:
    """Both pouches of one joint, SI, plus the pressure its torque is rated at."""

    name: str
    model: JointModel
    top: PouchGeometry
    bottom: PouchGeometry
    rated_pressure_pa: float


def joint_geometry(design: Design, joint: JointBase, axis: HingeAxis = DEFAULT_HINGE_AXIS) -> JointGeometry:
    """The joint's pouch geometry from the spec (mm -> m); a pouch not longer than the gap is a
    :class:`DesignError` located at its ``pouch.length_mm``."""
    model: JointModel = joint.model or design.joint_model
    h_top, h_bottom = pouch_offsets_m(design.layers, axis)
    l, w, g = (joint.pouch.length_mm * M_PER_MM, joint.pouch.width_mm * M_PER_MM, joint.gap_mm * M_PER_MM)
    if joint.pouch.length_mm <= joint.gap_mm:
        raise design.error(
            f"joint {joint.name!r}: pouch length {joint.pouch.length_mm:g} mm must exceed the gap "
            f"{joint.gap_mm:g} mm (the pouch is bonded to the links on both sides of the gap)",
            design.joint_field(joint.name) + ("pouch", "length_mm"),
        )
    rated = joint.rated_pressure_kpa if joint.rated_pressure_kpa is not None else design.rated_pressure_kpa
    return JointGeometry(
        name=joint.name,
        model=model,
        top=PouchGeometry(l, w, g, h_top, model),
        bottom=PouchGeometry(l, w, g, h_bottom, model),
        rated_pressure_pa=rated * PA_PER_KPA,
    )


@dataclass(frozen=True)
class LumpedParameters:
    """The lumped joint model of model.md section 2 for one joint, as the simulators use it.

    ``sources`` says where each value came from: ``identified`` (the design's ``identified``
    block), ``geometry`` (this module's pouch model) or ``default`` (a named constant).
    """

    c_k0_nm_per_rad_psi: float
    c_k1_nm_per_rad_psi: float
    c_b0_nms_per_rad_psi: float
    c_b1_nms_per_rad_psi: float
    theta_min_rad: float
    theta_max_rad: float
    sources: dict[str, Source] = field(default_factory=dict)


@dataclass(frozen=True)
class SideAnalysis:
    """Forward analysis of one pouch of a joint (its own frame: magnitudes, rad and N m)."""

    side: Side
    pouch: PouchGeometry
    limits: AngleLimits
    c_geometry_nm_per_rad_psi: float
    blocked_torque_nm: float
    """at the joint's rated pressure, flat clamp applied"""
    peak_torque_nm: float
    """the most the (clamped) torque curve gives at the rated pressure"""
    peak_torque_angle_rad: float
    """the bend at which it does"""


@dataclass(frozen=True)
class JointAnalysis:
    """Everything the pouch model says about one joint, and the lumped parameters in effect."""

    geometry: JointGeometry
    top: SideAnalysis
    bottom: SideAnalysis
    lumped: LumpedParameters


def peak_torque_nm(pouch: PouchGeometry, pressure_pa: float, upto_rad: float | None = None) -> tuple[float, float]:
    """(torque N m, bend rad): the peak of the clamped torque curve on ``[0, upto]`` (default:
    the side's angle limit), by a coarse scan polished with a bounded scalar search."""
    from scipy.optimize import minimize_scalar

    upto = angle_limits(pouch).limit_rad if upto_rad is None else upto_rad
    n = 64
    phis = [upto * i / n for i in range(n + 1)]
    taus = [pouch_torque_nm(pouch, pressure_pa, p) for p in phis]
    i = max(range(n + 1), key=lambda k: taus[k])
    lo, hi = phis[max(i - 1, 0)], phis[min(i + 1, n)]
    res = minimize_scalar(lambda p: -pouch_torque_nm(pouch, pressure_pa, p), bounds=(lo, hi), method="bounded")
    if -res.fun > taus[i]:
        return float(-res.fun), float(res.x)
    return taus[i], phis[i]


# The side analysis (root finds and a peak search) is a pure function of frozen values, and a
# design often repeats one joint many times: compute it once per distinct pouch.
@functools.lru_cache(maxsize=1024)
def _side(side: Side, pouch: PouchGeometry, rated_pa: float) -> SideAnalysis:
    limits = angle_limits(pouch)
    c = stiffness_coefficient_m3(pouch, limits.limit_rad) * PA_PER_PSI
    peak, at = peak_torque_nm(pouch, rated_pa, limits.limit_rad)
    return SideAnalysis(side, pouch, limits, c, blocked_torque_nm(pouch, rated_pa), peak, at)


def analyse_joint(design: Design, joint: JointBase, axis: HingeAxis = DEFAULT_HINGE_AXIS) -> JointAnalysis:
    """Forward analysis of one joint; identified values in the spec take precedence."""
    geom = joint_geometry(design, joint, axis)
    top = _side("top", geom.top, geom.rated_pressure_pa)
    bottom = _side("bottom", geom.bottom, geom.rated_pressure_pa)
    ident = joint.identified
    sources: dict[str, Source] = {}

    def pick(key: str, given: float | None, fallback: float, fallback_source: Source) -> float:
        sources[key] = "identified" if given is not None else fallback_source
        return given if given is not None else fallback

    def ident_of(attr: str) -> float | None:
        return getattr(ident, attr) if ident is not None else None

    theta_max_deg, theta_min_deg = ident_of("theta_max_deg"), ident_of("theta_min_deg")
    lumped = LumpedParameters(
        c_k0_nm_per_rad_psi=pick("c_k0_nm_per_rad_psi", ident_of("c_k0_nm_per_rad_psi"), top.c_geometry_nm_per_rad_psi, "geometry"),
        c_k1_nm_per_rad_psi=pick("c_k1_nm_per_rad_psi", ident_of("c_k1_nm_per_rad_psi"), bottom.c_geometry_nm_per_rad_psi, "geometry"),
        c_b0_nms_per_rad_psi=pick("c_b0_nms_per_rad_psi", ident_of("c_b0_nms_per_rad_psi"), DEFAULT_DAMPING_NMS_PER_RAD_PSI, "default"),
        c_b1_nms_per_rad_psi=pick("c_b1_nms_per_rad_psi", ident_of("c_b1_nms_per_rad_psi"), DEFAULT_DAMPING_NMS_PER_RAD_PSI, "default"),
        theta_min_rad=pick(
            "theta_min_rad", None if theta_min_deg is None else math.radians(theta_min_deg), -bottom.limits.limit_rad, "geometry"
        ),
        theta_max_rad=pick(
            "theta_max_rad", None if theta_max_deg is None else math.radians(theta_max_deg), top.limits.limit_rad, "geometry"
        ),
        sources=sources,
    )
    if lumped.theta_min_rad >= lumped.theta_max_rad:
        which = "theta_min_deg" if theta_min_deg is not None else "theta_max_deg"
        raise design.error(
            f"joint {joint.name!r}: theta_min ({math.degrees(lumped.theta_min_rad):.1f} deg) must be below "
            f"theta_max ({math.degrees(lumped.theta_max_rad):.1f} deg); one comes from the pouch geometry",
            design.joint_field(joint.name) + ("identified", which),
        )
    return JointAnalysis(geom, top, bottom, lumped)


def lumped_parameters(design: Design, joint: JointBase) -> LumpedParameters:
    """The lumped parameters (model.md section 2) the simulators use for ``joint``.

    Identified values in the spec win; otherwise ``c_k*`` and the angle limits come from the pouch
    geometry and damping from :data:`DEFAULT_DAMPING_NMS_PER_RAD_PSI`. ``theta_max > 0`` is the top
    pouch's side, ``theta_min < 0`` the bottom's.
    """
    return analyse_joint(design, joint).lumped


def joint_torque_curve(pouch: PouchGeometry, pressure_pa: float, phis_rad: Sequence[float]) -> list[float]:
    """``pouch_torque_nm`` at each bend angle (own frame), N m."""
    unit = [torque_per_pascal_m3(pouch, p) for p in phis_rad]
    return [pressure_pa * u for u in unit]


# --- inverse design ---------------------------------------------------------------------------

DEFAULT_SEAL_MARGIN_MM: float = Pouch.model_fields["seal_margin_mm"].default
"""The spec's default bonded band around a pouch interior (``Pouch.seal_margin_mm``), mm."""

MIN_GAP_MM = 0.5
"""Narrowest gap the inverse design proposes. Assumption: about two FR4 sheet thicknesses (0.254
mm) and four kerfs (0.12 mm); narrower slots char and may not release cleanly."""

MIN_POUCH_INTERIOR_MM = 2.0
"""Smallest pouch interior side the inverse design proposes. Assumption: about two channel widths
(1 mm default), below which the interior does not inflate evenly from its inlet."""

DEFAULT_MAX_POUCH_LENGTH_MM = 40.0
"""Upper bound on the proposed pouch length across the gap when none is given: the longest link of
the thesis-like designs in ``designs/`` is 40 mm, and a pouch's ends sit on the two links."""

PROPOSAL_STEP_MM = 0.1
"""Proposals are rounded to this step (laser cutting resolution is far finer; drawings read better)."""

TargetName = Literal["angle", "torque"]


@dataclass(frozen=True)
class JointTargets:
    """What a joint must do, and the room it has (SI)."""

    angle_rad: float
    """the joint must bend at least this far each way (its range is ``[-angle, +angle]``)"""
    torque_nm: float
    """torque each pouch must give at ``pressure_pa`` and bend ``torque_angle_rad`` (default:
    blocked, at the flat joint with the flat clamp)"""
    pressure_pa: float
    max_width_m: float
    """room along the joint axis for the whole pouch *including* its seal margins"""
    offsets_m: tuple[float, float]
    """``h`` of the top and bottom pouch (see :func:`pouch_offsets_m`)"""
    model: JointModel = "pin_hinge"
    seal_margin_m: float = DEFAULT_SEAL_MARGIN_MM * M_PER_MM
    gap_m: float | None = None
    """a fixed gap; ``None`` lets the search choose the narrowest gap that works"""
    max_length_m: float = DEFAULT_MAX_POUCH_LENGTH_MM * M_PER_MM
    torque_angle_rad: float = 0.0
    """bend at which the torque target holds; 0 is the blocked torque ``laminate check`` reports"""

    @property
    def max_interior_width_m(self) -> float:
        return self.max_width_m - 2.0 * self.seal_margin_m

    def problems(self) -> list[str]:
        """What is wrong with these targets as input (empty if nothing)."""
        out = []
        if not 0 < self.angle_rad <= math.pi:
            out.append("the angle range must be more than 0 and at most 180 degrees (each way)")
        if self.torque_nm <= 0 or self.pressure_pa <= 0:
            out.append("torque and pressure must be positive")
        if not 0 <= self.torque_angle_rad <= self.angle_rad:
            out.append("the torque angle must be at least 0 and within the angle range")
        if self.max_interior_width_m < MIN_POUCH_INTERIOR_MM * M_PER_MM - 1e-12:
            out.append(
                f"a max width of {self.max_width_m / M_PER_MM:g} mm leaves "
                f"{self.max_interior_width_m / M_PER_MM:g} mm for the pouch interior after two "
                f"{self.seal_margin_m / M_PER_MM:g} mm seal margins; at least {MIN_POUCH_INTERIOR_MM:g} mm is needed"
            )
        if self.max_length_m > SPEC_MAX_POUCH_MM * M_PER_MM + 1e-12:
            out.append(f"the max length cannot exceed the spec's {SPEC_MAX_POUCH_MM:g} mm")
        if self.gap_m is not None and self.gap_m > SPEC_MAX_GAP_MM * M_PER_MM + 1e-12:
            out.append(f"the gap cannot exceed the spec's {SPEC_MAX_GAP_MM:g} mm")
        lo = max(MIN_POUCH_INTERIOR_MM * M_PER_MM, self.gap_m or 0.0)
        if self.max_length_m <= lo:
            out.append(f"the max length must exceed {lo / M_PER_MM:g} mm (the gap and the smallest pouch)")
        if self.gap_m is not None and self.gap_m <= 0:
            out.append("the gap must be positive")
        if min(self.offsets_m) <= 0:
            out.append("the stack gives a non-positive pouch offset")
        return out


@dataclass(frozen=True)
class JointProposal:
    """A proposed pouch and gap, analysed forward against the targets (SI)."""

    targets: JointTargets
    length_m: float
    width_m: float
    gap_m: float
    reach_rad: float
    """the smaller of the two sides' angle limits"""
    binding: tuple[LimitName, LimitName]
    """the binding limit of the top and bottom side"""
    torque_nm: float
    """the smaller torque of the two pouches at the target pressure and torque angle"""
    best_reach_rad: float
    """the most any pouch within the bounds can bend (each way)"""
    best_torque_nm: float
    """the most torque any pouch within the bounds gives at the target pressure and angle"""
    unmet: tuple[TargetName, ...]

    @property
    def met(self) -> bool:
        return not self.unmet

    def pouches(self) -> tuple[PouchGeometry, PouchGeometry]:
        t = self.targets
        return tuple(  # type: ignore[return-value]
            PouchGeometry(self.length_m, self.width_m, self.gap_m, h, t.model) for h in t.offsets_m
        )


def _pouches(l: float, w: float, g: float, targets: JointTargets) -> list[PouchGeometry]:
    return [PouchGeometry(l, w, g, h, targets.model) for h in targets.offsets_m]


def _reach(l: float, g: float, targets: JointTargets) -> float:
    """The smaller side's angle limit of a pouch ``l`` over gap ``g`` (width does not matter), rad."""
    if l <= g:
        return 0.0
    return min(angle_limits(p).limit_rad for p in _pouches(l, 1.0, g, targets))


def _torque_per_width(l: float, g: float, targets: JointTargets) -> float:
    """Torque per metre of pouch width at the target pressure and torque angle (smaller side),
    N m/m. The width enters only the tension, so the torque is linear in it."""
    return min(_torque_within_reach(PouchGeometry(l, 1.0, g, h, targets.model), targets) for h in targets.offsets_m)


def _torque_within_reach(pouch: PouchGeometry, targets: JointTargets) -> float:
    """The pouch's torque at the target pressure and torque angle; 0 if it cannot bend that far."""
    phi = targets.torque_angle_rad
    if phi > 0 and phi > angle_limits(pouch).limit_rad:
        return 0.0
    return pouch_torque_nm(pouch, targets.pressure_pa, phi)


def _torque_length_m(g: float, torque_nm: float, targets: JointTargets) -> float | None:
    """Shortest pouch over gap ``g`` that gives ``torque_nm`` at the full width, m (None: none)."""
    w = targets.max_interior_width_m
    lo = max(g * (1.0 + 1e-6), MIN_POUCH_INTERIOR_MM * M_PER_MM)
    hi = targets.max_length_m
    if lo > hi or _torque_per_width(hi, g, targets) * w < torque_nm:
        return None
    if _torque_per_width(lo, g, targets) * w >= torque_nm:
        return lo
    # torque grows with length (tension ~ l, and the arm with it once bent)
    return brentq(lambda l: _torque_per_width(l, g, targets) * w - torque_nm, lo, hi, xtol=1e-10)


def spec_upper_bound(model: type, field_name: str) -> float:
    """The ``le`` bound of a spec field (so proposals always validate against the spec)."""
    for item in model.model_fields[field_name].metadata:  # type: ignore[attr-defined]
        if getattr(item, "le", None) is not None:
            return float(item.le)
    raise KeyError(field_name)


SPEC_MAX_GAP_MM = spec_upper_bound(JointBase, "gap_mm")
SPEC_MAX_POUCH_MM = spec_upper_bound(Pouch, "length_mm")


def _gap_bounds_m(targets: JointTargets) -> tuple[float, float]:
    if targets.gap_m is not None:
        return targets.gap_m, targets.gap_m
    return MIN_GAP_MM * M_PER_MM, min(targets.max_length_m, SPEC_MAX_GAP_MM * M_PER_MM)


def _collision_gap_m(angle_rad: float, targets: JointTargets) -> float:
    """Narrowest gap whose collision limit is at least ``angle_rad`` on both sides, m."""
    h = max(targets.offsets_m)
    if targets.model == "pin_hinge":
        return 2.0 * h * math.tan(angle_rad / 2.0)
    return h * angle_rad


def _length_grid(g: float, targets: JointTargets, l_min: float = 0.0, n: int = 60) -> list[float]:
    """Geometric grid of pouch lengths over gap ``g``, from ``l_min`` (or the smallest) to the bound."""
    lo = max(g * (1.0 + 1e-6), MIN_POUCH_INTERIOR_MM * M_PER_MM, l_min)
    hi = targets.max_length_m
    if lo > hi * (1.0 + 1e-9):
        return []
    if lo >= hi:
        return [hi]
    return [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)]


def _shortest_length_m(g: float, angle_rad: float, targets: JointTargets, l_min: float = 0.0) -> float | None:
    """Shortest pouch at least ``l_min`` long over gap ``g`` that bends ``angle_rad`` each way, m.

    A grid, then brentq between the last short and the first long-enough length (the stroke need
    not be monotonic in length for the arc model with a tiny offset, hence no bare root find).
    """
    previous = None
    for l in _length_grid(g, targets, l_min):
        if _reach(l, g, targets) >= angle_rad:
            if previous is None:
                return l
            return brentq(lambda x: _reach(x, g, targets) - angle_rad, previous, l, xtol=1e-10)
        previous = l
    return None


def _best_reach(targets: JointTargets) -> tuple[float, float, float]:
    """(reach rad, l m, g m): the most a pouch within the bounds can bend each way."""
    from scipy.optimize import minimize

    g_lo, g_hi = _gap_bounds_m(targets)
    gaps = [g_lo] if g_lo == g_hi else [g_lo * (g_hi / g_lo) ** (i / 24) for i in range(25)]
    best = (0.0, 0.0, g_lo)
    for g in gaps:
        for l in _length_grid(g, targets, n=24):
            r = _reach(l, g, targets)
            if r > best[0]:
                best = (r, l, g)
    if best[0] == 0.0:
        return best
    # polish on the continuous bounds; the grid point stays the answer if polishing does worse
    scale = M_PER_MM
    lo_l = MIN_POUCH_INTERIOR_MM * M_PER_MM
    if g_lo == g_hi:
        res = minimize(lambda x: -_reach(x[0] * scale, g_lo, targets), [best[1] / scale],
                       method="Nelder-Mead", bounds=[(max(lo_l, g_lo) / scale, targets.max_length_m / scale)])
        cand = (-res.fun, res.x[0] * scale, g_lo)
    else:
        res = minimize(lambda x: -_reach(x[0] * scale, x[1] * scale, targets), [best[1] / scale, best[2] / scale],
                       method="Nelder-Mead", bounds=[(lo_l / scale, targets.max_length_m / scale), (g_lo / scale, g_hi / scale)])
        cand = (-res.fun, res.x[0] * scale, res.x[1] * scale)
    return cand if cand[0] > best[0] else best


def _smallest_pouch(
    angle_rad: float, torque_nm: float, targets: JointTargets, best: tuple[float, float, float]
) -> tuple[float, float, float]:
    """(l, w, g), m: the narrowest gap that admits both goals, then the smallest pouch footprint.

    Narrow gaps first: the gap is unsupported film, and a wide gap lets the axis wander (the arc
    model rewards wide gaps with stroke; fix the gap to explore that). On that gap the footprint
    ``(l + 2m)(w + 2m)`` is minimised over the length (bounded scalar search), the width being the
    least that gives the torque at that length (torque is linear in width).
    """
    from scipy.optimize import minimize_scalar

    w_max = targets.max_interior_width_m
    w_min = MIN_POUCH_INTERIOR_MM * M_PER_MM
    m = targets.seal_margin_m

    def shortest(g_: float) -> float | None:
        l_t = _torque_length_m(g_, torque_nm, targets)
        return None if l_t is None else _shortest_length_m(g_, angle_rad, targets, l_t)

    if targets.gap_m is not None:
        g = targets.gap_m
        l_a = shortest(g)
    else:
        g = max(MIN_GAP_MM * M_PER_MM, _collision_gap_m(angle_rad, targets) * (1.0 + 1e-9))
        l_a = shortest(g) if g <= _gap_bounds_m(targets)[1] else None
        if l_a is None:
            # only the arc model gains stroke from a wider gap: scan wider gaps, then bisect
            g_hi = _gap_bounds_m(targets)[1]
            wider = [g * (g_hi / g) ** (i / 24) for i in range(1, 25)] if g < g_hi else []
            found = next((x for x in wider if shortest(x) is not None), None)
            if found is not None:
                lo, hi = ([g] + wider)[wider.index(found)], found
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if shortest(mid) is not None else (mid, hi)
                g, l_a = hi, shortest(hi)
    if l_a is None:
        # no pouch meets both goals together (or the goal is the best reach itself): take the
        # best-reach point, with all the width it is allowed for torque
        return best[1], w_max, best[2]

    def width(l: float) -> float:
        per_width = _torque_per_width(l, g, targets)
        return w_max if per_width <= 0 else min(max(torque_nm / per_width, w_min), w_max)

    def footprint(l: float) -> float:
        return (l + 2 * m) * (width(l) + 2 * m)

    candidates = [l_a]
    if l_a < targets.max_length_m:
        res = minimize_scalar(footprint, bounds=(l_a, targets.max_length_m), method="bounded",
                              options={"xatol": 1e-7})
        candidates.append(float(res.x))
    ok = [l for l in candidates if _reach(l, g, targets) >= angle_rad and
          _torque_per_width(l, g, targets) * width(l) >= torque_nm * (1 - 1e-9)]
    l = min(ok or [l_a], key=footprint)
    return l, width(l), g


def _evaluate(l: float, w: float, g: float, targets: JointTargets) -> tuple[float, tuple[LimitName, LimitName], float]:
    pouches = _pouches(l, w, g, targets)
    limits = [angle_limits(p) for p in pouches]
    torque = min(_torque_within_reach(p, targets) for p in pouches)
    return min(x.limit_rad for x in limits), (limits[0].binding, limits[1].binding), torque


def _ceil_step(x_m: float) -> float:
    step = PROPOSAL_STEP_MM
    return round(math.ceil(x_m / M_PER_MM / step - 1e-6) * step, 6) * M_PER_MM


def _floor_step(x_m: float) -> float:
    step = PROPOSAL_STEP_MM
    return round(math.floor(x_m / M_PER_MM / step + 1e-6) * step, 6) * M_PER_MM


def propose_joint(targets: JointTargets) -> JointProposal:
    """Propose pouch length, width and gap meeting ``targets``, or the best attempt.

    A target no pouch within the bounds can meet is replaced by the best any pouch can do, so the
    attempt still meets the other targets; ``unmet`` names what was missed. The proposal is
    rounded up to :data:`PROPOSAL_STEP_MM` and analysed forward, so what it reports is what the
    rounded geometry gives. Raises ``ValueError`` for bad targets (see ``JointTargets.problems``).
    """
    problems = targets.problems()
    if problems:
        raise ValueError("; ".join(problems))
    best = _best_reach(targets)
    g_lo, g_hi = _gap_bounds_m(targets)
    # the torque at a bend needs a gap wide enough to get there: try the gaps too
    gaps = [g_lo] if g_lo == g_hi else [g_lo * (g_hi / g_lo) ** (i / 24) for i in range(24)]
    best_torque = max(
        _torque_per_width(targets.max_length_m, g, targets) * targets.max_interior_width_m
        for g in gaps if g < targets.max_length_m
    )
    angle_goal = targets.angle_rad if best[0] >= targets.angle_rad else best[0] * (1 - 1e-9)
    torque_goal = targets.torque_nm if best_torque >= targets.torque_nm else best_torque * (1 - 1e-9)
    l, w, g = _smallest_pouch(angle_goal, torque_goal, targets, best)

    # round to the step: up where it only helps, within the bounds; then the first candidate
    # (narrowest gap, then shortest pouch) whose forward analysis meets the goals
    step = PROPOSAL_STEP_MM * M_PER_MM
    l_max_r = _floor_step(targets.max_length_m)
    w_r = min(_ceil_step(w), _floor_step(targets.max_interior_width_m))
    gaps = [g] if targets.gap_m is not None else sorted({_floor_step(g), _ceil_step(g)})
    gaps = [x for x in gaps if min(g, MIN_GAP_MM * M_PER_MM) - 1e-12 <= x <= SPEC_MAX_GAP_MM * M_PER_MM + 1e-12]

    def meets(l_: float, g_: float) -> bool:
        reach, _, torque = _evaluate(l_, w_r, g_, targets)
        return reach >= angle_goal * (1 - 1e-9) and torque >= torque_goal * (1 - 1e-9)

    chosen = None
    for g_r in gaps:
        l_r = max(_ceil_step(l), g_r + step)
        for _ in range(int(round((l_max_r - l_r) / step)) + 1 if l_r <= l_max_r else 0):
            if meets(l_r, g_r):
                chosen = (l_r, w_r, g_r)
                break
            l_r = round(l_r / M_PER_MM + PROPOSAL_STEP_MM, 6) * M_PER_MM
        if chosen:
            break
    if chosen is None and targets.gap_m is None and l - g < 1.5 * step:
        # a pouch no longer than its gap (arc model, large angles): keep one step between them
        l_r = _ceil_step(l) + step
        while chosen is None and l_r <= l_max_r + 1e-12:
            if meets(l_r, l_r - step):
                chosen = (l_r, w_r, round(l_r / M_PER_MM - PROPOSAL_STEP_MM, 6) * M_PER_MM)
            l_r = round(l_r / M_PER_MM + PROPOSAL_STEP_MM, 6) * M_PER_MM
    # at the bounds (a best attempt) the unrounded point can be the better one
    l_r, w_r, g_r = chosen if chosen else (l, w, g)

    reach, binding, torque = _evaluate(l_r, w_r, g_r, targets)
    unmet: list[TargetName] = []
    if reach < targets.angle_rad * (1 - 1e-9):
        unmet.append("angle")
    if torque < targets.torque_nm * (1 - 1e-9):
        unmet.append("torque")
    return JointProposal(
        targets=targets, length_m=l_r, width_m=w_r, gap_m=g_r, reach_rad=reach, binding=binding,
        torque_nm=torque, best_reach_rad=max(best[0], reach), best_torque_nm=best_torque, unmet=tuple(unmet),
    )
