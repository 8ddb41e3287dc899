"""The ``joints`` section of ``laminate check``: angle limits, lumped parameters, blocked torque.

Torques are shown first at the pressure the pumps can hold (``sustained_kpa``: their DC gain at
12 V, :func:`laminate.pneumatics.pumps.sustained_pressures_kpa`, 16.5 kPa for Table 2's pumps; what the
simulators and the feasibility check plan with), the rating (``rated_pressure_kpa``) beside it.

:func:`joints_report` is JSON-ready (plain dicts, floats, strings; ``null`` for a limit that is
never reached); :func:`joints_table` renders the same numbers for people.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from rich.table import Table

from laminate.design.spec import Design
from laminate.joint_physics import (
    DEFAULT_HINGE_AXIS,
    FLAT_CLAMP_CONTRACTION,
    NMM_PER_NM,
    PA_PER_KPA,
    AngleLimits,
    JointAnalysis,
    analyse_joint,
    blocked_torque_nm,
    peak_torque_nm,
)

UNITS = {
    "theta_min_deg": "deg",
    "theta_max_deg": "deg",
    "limits_deg": "deg",
    "offset_mm": "mm",
    "c0": "N m/(rad psi)",
    "c1": "N m/(rad psi)",
    "c0_geometry": "N m/(rad psi)",
    "c1_geometry": "N m/(rad psi)",
    "c_b0": "N m s/(rad psi)",
    "c_b1": "N m s/(rad psi)",
    "rated_pressure_kpa": "kPa",
    "torque_pressure_kpa": "kPa",
    "blocked_torque_nmm": "N mm",
    "peak_torque_nmm": "N mm",
    "peak_torque_at_deg": "deg",
    "blocked_torque_at_rating_nmm": "N mm",
    "peak_torque_at_rating_nmm": "N mm",
}
"""Units of the numbers in each joint entry (also given as the entry's ``units``)."""

# JSON key -> LumpedParameters field, for ``sources``
_SOURCE_KEYS = {
    "c0": "c_k0_nm_per_rad_psi",
    "c1": "c_k1_nm_per_rad_psi",
    "c_b0": "c_b0_nms_per_rad_psi",
    "c_b1": "c_b1_nms_per_rad_psi",
    "theta_min": "theta_min_rad",
    "theta_max": "theta_max_rad",
}


def _num(x: float, digits: int = 6) -> float | None:
    """A finite float to ``digits`` significant digits (stable JSON), ``None`` for infinity."""
    if not math.isfinite(x):
        return None
    return float(f"{x:.{digits}g}")


def _limits_deg(limits: AngleLimits) -> dict[str, float | None]:
    return {
        "stroke": _num(math.degrees(limits.stroke_rad)),
        "collision": _num(math.degrees(limits.collision_rad)),
        "fold_flat": _num(math.degrees(limits.fold_flat_rad)),
    }


def _torques_nmm(analysis: JointAnalysis, pressure_pa: float) -> tuple[dict[str, float | None], dict[str, float | None]]:
    """(blocked, peak) torque of each pouch at ``pressure_pa``, N mm."""
    sides = {"top": analysis.top, "bottom": analysis.bottom}
    blocked = {k: _num(blocked_torque_nm(s.pouch, pressure_pa) * NMM_PER_NM) for k, s in sides.items()}
    peak = {k: _num(peak_torque_nm(s.pouch, pressure_pa, s.limits.limit_rad)[0] * NMM_PER_NM) for k, s in sides.items()}
    return blocked, peak


def joint_entry(analysis: JointAnalysis, sustained_kpa: float | None = None) -> dict[str, Any]:
    """One joint's JSON entry; torques at ``sustained_kpa`` (the pumps' largest sustained
    pressure), else at the rating, and at the rating beside them."""
    lumped, geom = analysis.lumped, analysis.geometry
    sources = {key: lumped.sources[field] for key, field in _SOURCE_KEYS.items()}
    rated_kpa = geom.rated_pressure_pa / PA_PER_KPA
    at_kpa = sustained_kpa if sustained_kpa is not None else rated_kpa
    blocked, peak = _torques_nmm(analysis, at_kpa * PA_PER_KPA)
    return {
        "name": geom.name,
        "model": geom.model,
        "hinge_axis": DEFAULT_HINGE_AXIS,
        "offset_mm": {"top": _num(geom.top.offset_m * 1e3), "bottom": _num(geom.bottom.offset_m * 1e3)},
        "theta_min_deg": _num(math.degrees(lumped.theta_min_rad)),
        "theta_max_deg": _num(math.degrees(lumped.theta_max_rad)),
        # the top pouch sets theta_max, the bottom pouch theta_min
        "binding_min": "identified" if sources["theta_min"] == "identified" else analysis.bottom.limits.binding,
        "binding_max": "identified" if sources["theta_max"] == "identified" else analysis.top.limits.binding,
        "limits_deg": {"top": _limits_deg(analysis.top.limits), "bottom": _limits_deg(analysis.bottom.limits)},
        "c0": _num(lumped.c_k0_nm_per_rad_psi),
        "c1": _num(lumped.c_k1_nm_per_rad_psi),
        "c0_geometry": _num(analysis.top.c_geometry_nm_per_rad_psi),
        "c1_geometry": _num(analysis.bottom.c_geometry_nm_per_rad_psi),
        "c_b0": _num(lumped.c_b0_nms_per_rad_psi),
        "c_b1": _num(lumped.c_b1_nms_per_rad_psi),
        "sources": sources,
        "rated_pressure_kpa": _num(rated_kpa),
        "torque_pressure_kpa": _num(at_kpa),
        "torque_pressure": "pumps' largest sustained pressure" if sustained_kpa is not None else "rating",
        "blocked_torque_nmm": blocked,
        "peak_torque_nmm": peak,
        "blocked_torque_at_rating_nmm": {
            "top": _num(analysis.top.blocked_torque_nm * NMM_PER_NM),
            "bottom": _num(analysis.bottom.blocked_torque_nm * NMM_PER_NM),
        },
        "peak_torque_at_rating_nmm": {
            "top": _num(analysis.top.peak_torque_nm * NMM_PER_NM),
            "bottom": _num(analysis.bottom.peak_torque_nm * NMM_PER_NM),
        },
        "peak_torque_at_deg": {
            "top": _num(math.degrees(analysis.top.peak_torque_angle_rad)),
            "bottom": _num(-math.degrees(analysis.bottom.peak_torque_angle_rad)),
        },
        "flat_clamp_contraction": FLAT_CLAMP_CONTRACTION,
        "units": dict(UNITS),
    }


def joints_report(design: Design, sustained_kpa: Mapping[str, float] | None = None) -> list[dict[str, Any]]:
    """The ``joints`` list of ``laminate check --json``: one entry per joint, in file order, its
    torques at ``sustained_kpa[joint]`` (the pumps' largest sustained pressure) where given.

    Raises :class:`~laminate.design.errors.DesignError` (located) for a pouch no longer than its gap or
    identified limits that cross the geometric ones.
    """
    given = sustained_kpa or {}
    return [joint_entry(analyse_joint(design, joint), given.get(joint.name)) for joint in design.joints]


def _angle_cell(entry: dict[str, Any], key: str) -> str:
    """``+88.8°`` over its binding limit; with identified limits, the geometric one below."""
    side, sign = ("top", 1.0) if key == "max" else ("bottom", -1.0)
    deg, binding = entry[f"theta_{key}_deg"], entry[f"binding_{key}"]
    cell = f"{deg:+.1f}°\n[dim]{binding.replace('_', ' ')}[/]"
    if binding == "identified":
        limits = {k: v for k, v in entry["limits_deg"][side].items() if v is not None}
        name = min(limits, key=lambda k: limits[k])
        cell += f"\n[dim]geom. {sign * limits[name]:+.1f}° {name.replace('_', ' ')}[/]"
    return cell


def _c_cell(entry: dict[str, Any], key: str, mark: str) -> str:
    cell = f"{entry[key]:.3g}{mark}"
    if mark:
        cell += f"\n[dim]geom. {entry[key + '_geometry']:.3g}[/]"
    return cell


def _torque_cell(entry: dict[str, Any]) -> str:
    """Blocked / peak torque at the pumps' pressure, then at the rating; one line each when both
    pouches agree, else top (+) and bottom (-)."""
    at = entry["peak_torque_at_deg"]
    lines = []
    for blocked, peak, label in ((entry["blocked_torque_nmm"], entry["peak_torque_nmm"], _pressure_label(entry)),
                                 (entry["blocked_torque_at_rating_nmm"], entry["peak_torque_at_rating_nmm"],
                                  f"@ {entry['rated_pressure_kpa']:g} kPa rating")):
        symmetric = blocked["top"] == blocked["bottom"] and peak["top"] == peak["bottom"]
        rows = [("", "top")] if symmetric else [("+ ", "top"), ("- ", "bottom")]
        lines += [f"{prefix}{blocked[side]:.3g} / {peak[side]:.3g} [dim]({at[side]:+.0f}°)[/]" for prefix, side in rows]
        lines.append(f"[dim]{label}[/]")
        if entry["torque_pressure"] == "rating":
            break
    return "\n".join(lines)


def _pressure_label(entry: dict[str, Any]) -> str:
    """Where the first torques are: the pumps' pressure, or the rating when none is known."""
    if entry["torque_pressure"] == "rating":
        return f"@ {entry['rated_pressure_kpa']:g} kPa rating"
    return f"@ {entry['torque_pressure_kpa']:.3g} kPa pumps"


def joints_table(design: Design, sustained_kpa: Mapping[str, float] | None = None) -> Table:
    """A rich table of :func:`joints_report`'s numbers."""
    entries = joints_report(design, sustained_kpa)
    table = Table(
        title="Joints (pouch model, docs/model.md §6)",
        caption=(
            "c: N m/(rad psi), * identified. Torque of each pouch at the pressure its pumps sustain (DC gain x 12 V), "
            f"then at its rating: blocked (flat joint, tension clamped at {FLAT_CLAMP_CONTRACTION:.0%} contraction) / "
            "peak (at bend)."
        ),
        title_justify="left",
        caption_justify="left",
    )
    for header in ("joint", "model", "θ min", "θ max", "c0", "c1", "torque N mm\nblocked / peak"):
        table.add_column(header, justify="left" if header in ("joint", "model") else "right")
    for e in entries:
        mark = {k: "*" if v == "identified" else "" for k, v in e["sources"].items()}
        table.add_row(
            e["name"],
            {"pin_hinge": "pin", "arc_flexure": "arc"}.get(e["model"], e["model"]),
            _angle_cell(e, "min"),
            _angle_cell(e, "max"),
            _c_cell(e, "c0", mark["c0"]),
            _c_cell(e, "c1", mark["c1"]),
            _torque_cell(e),
        )
    return table
