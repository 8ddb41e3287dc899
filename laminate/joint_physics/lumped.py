"""A design's joint as the simulators see it: its two pouches from the spec (mm -> m), their
forward analysis, and the lumped parameters of docs/model.md §2 in effect (identified values from
the spec where given, else geometry and Table 2's damping)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

from laminate.joint_physics.hinge import DEFAULT_HINGE_AXIS, HingeAxis, PouchGeometry, pouch_offsets_m
from laminate.joint_physics.limits import AngleLimits, angle_limits
from laminate.joint_physics.torque import blocked_torque_nm, peak_torque_nm, stiffness_coefficient_m3
from laminate.joint_physics.units import M_PER_MM, PA_PER_KPA, PA_PER_PSI

if TYPE_CHECKING:
    from laminate.design.spec import Design, JointBase, JointModel

DEFAULT_DAMPING_NMS_PER_RAD_PSI = 1e-4
"""Pressure-to-damping when a joint has none identified: Table 2 of the thesis (``c_b0``, ``c_b1``,
N m s/psi as printed, per radian per second). Damping has no geometric model here."""


Side = Literal["top", "bottom"]
Source = Literal["identified", "geometry", "default"]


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
    """The lumped joint model of docs/model.md §2 for one joint, as the simulators use it.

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
        c_k0_nm_per_rad_psi=pick("c_k0_nm_per_rad_psi", ident_of("c_k0_nm_per_rad_psi"),
                                 top.c_geometry_nm_per_rad_psi, "geometry"),
        c_k1_nm_per_rad_psi=pick("c_k1_nm_per_rad_psi", ident_of("c_k1_nm_per_rad_psi"),
                                 bottom.c_geometry_nm_per_rad_psi, "geometry"),
        c_b0_nms_per_rad_psi=pick("c_b0_nms_per_rad_psi", ident_of("c_b0_nms_per_rad_psi"),
                                  DEFAULT_DAMPING_NMS_PER_RAD_PSI, "default"),
        c_b1_nms_per_rad_psi=pick("c_b1_nms_per_rad_psi", ident_of("c_b1_nms_per_rad_psi"),
                                  DEFAULT_DAMPING_NMS_PER_RAD_PSI, "default"),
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
    """The lumped parameters (docs/model.md §2) the simulators use for ``joint``.

    Identified values in the spec win; otherwise ``c_k*`` and the angle limits come from the pouch
    geometry and damping from :data:`DEFAULT_DAMPING_NMS_PER_RAD_PSI`. ``theta_max > 0`` is the top
    pouch's side, ``theta_min < 0`` the bottom's.
    """
    return analyse_joint(design, joint).lumped

