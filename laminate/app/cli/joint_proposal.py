"""What ``laminate design-joint`` prints about a proposal: the table, why a target is missed, and
the YAML joint block. Imported when the command runs (it needs the pouch model and the spec)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import yaml
from rich.console import Console
from rich.table import Table

from laminate.joint_physics import (
    FLAT_CLAMP_CONTRACTION,
    M_PER_MM,
    NMM_PER_NM,
    PA_PER_KPA,
    JointProposal,
    JointTargets,
    PouchGeometry,
    angle_limits,
    peak_torque_nm,
    pouch_torque_nm,
    propose_joint,
    stroke_limit_rad,
)


def _mm(x_m: float) -> float:
    return round(x_m / M_PER_MM, 4)


def joint_block(proposal: JointProposal, name: str) -> dict[str, Any]:
    """The proposal as a ``ChainJoint`` mapping (what goes under a link's ``joint:``)."""
    t = proposal.targets
    return {
        "name": name,
        "gap_mm": _mm(proposal.gap_m),
        "pouch": {
            "length_mm": _mm(proposal.length_m),
            "width_mm": _mm(proposal.width_m),
            "seal_margin_mm": _mm(t.seal_margin_m),
        },
        "model": t.model,
        "rated_pressure_kpa": round(t.pressure_pa / PA_PER_KPA, 4),
    }


def _end_torque_nmm(proposal: JointProposal) -> float:
    """Torque the weaker pouch still gives at the end of the target range (0 past its stroke)."""
    phi = min(proposal.targets.angle_rad, proposal.reach_rad)
    return min(pouch_torque_nm(p, proposal.targets.pressure_pa, phi) for p in proposal.pouches()) * NMM_PER_NM


def _torque_label(t: JointTargets) -> str:
    where = "blocked" if t.torque_angle_rad == 0 else f"at {math.degrees(t.torque_angle_rad):g}°"
    return f"torque {where} @ {t.pressure_pa / PA_PER_KPA:g} kPa"


def _peak(proposal: JointProposal) -> tuple[float, float]:
    """(N mm, deg): the weaker pouch's peak torque over its range at the target pressure."""
    peaks = [peak_torque_nm(p, proposal.targets.pressure_pa) for p in proposal.pouches()]
    tau, phi = min(peaks)
    return tau * NMM_PER_NM, math.degrees(phi)


def pin_hinge_stroke_ceiling_rad() -> float:
    """The most a pin-hinge pouch can bend, its stroke limit as h/l -> 0, rad (2 acos(2/pi)).

    With h = 0 the chord ``l cos(phi/2)`` scales with ``l`` and ignores the gap, so any length
    and gap give the same limit; a real offset h > 0 only lowers it.
    """
    return stroke_limit_rad(PouchGeometry(length_m=1.0, width_m=1.0, gap_m=0.5, offset_m=0.0, model="pin_hinge"))


def _angle_reason(proposal: JointProposal) -> str:
    """Why the proposal bends no further: the limit binding on its weaker side, in the user's terms."""
    t = proposal.targets
    side = min((angle_limits(p) for p in proposal.pouches()), key=lambda x: x.limit_rad)
    ceiling = math.degrees(pin_hinge_stroke_ceiling_rad())
    pin_cap = (f"; even then a pin-hinge pouch's stroke stays below {ceiling:.1f} deg"
               if t.model == "pin_hinge" and math.degrees(t.angle_rad) >= ceiling else "")
    if side.binding == "collision":
        if t.gap_m is None:
            return (f"the links meet at the pouch plane at ±{math.degrees(side.collision_rad):.1f} deg across "
                    f"the {_mm(proposal.gap_m):g} mm gap{pin_cap}")
        free = propose_joint(dataclasses.replace(t, gap_m=None))
        hint = f"; without --gap the search takes {_mm(free.gap_m):g} mm" if "angle" not in free.unmet else ""
        return (f"the given --gap {_mm(t.gap_m):g} mm collides at ±{math.degrees(side.collision_rad):.1f} deg: "
                f"the links meet at the pouch plane; widen --gap{hint}{pin_cap}")
    if t.model == "pin_hinge":
        if math.degrees(t.angle_rad) >= ceiling:
            return (f"a pin-hinge pouch's stroke stays below {ceiling:.1f} deg however long it is "
                    "(straight-chord limit as h/l -> 0)")
        return (f"the stroke of a pouch at most --max-length {t.max_length_m / M_PER_MM:g} mm long; a longer "
                f"pouch bends further, toward {ceiling:.1f} deg")
    return "within the length and gap bounds"


def verdict_lines(proposal: JointProposal) -> list[str]:
    t = proposal.targets
    lines = []
    if "angle" in proposal.unmet:
        why = _angle_reason(proposal)
        lines.append(
            f"cannot meet the angle range: ±{math.degrees(t.angle_rad):g} deg asked, at most "
            f"±{math.degrees(proposal.best_reach_rad):.1f} deg is reachable ({why})"
        )
    if "torque" in proposal.unmet:
        hint = "widen --max-width, raise --max-length or --pressure"
        if t.torque_angle_rad == 0:
            hint += "; the torque grows as the joint bends: --torque-at asks for it at an angle"
        lines.append(
            f"cannot meet the torque: {t.torque_nm * NMM_PER_NM:g} N mm asked, at most "
            f"{proposal.best_torque_nm * NMM_PER_NM:.3g} N mm within the width and length bounds ({hint})"
        )
    return lines


def proposal_table(proposal: JointProposal) -> Table:
    t = proposal.targets
    table = Table(title="proposed joint", title_justify="left")
    table.add_column("")
    table.add_column("asked", justify="right")
    table.add_column("proposal gives", justify="right")
    binding = " / ".join(b.replace("_", " ") for b in proposal.binding)
    table.add_row("angle each way", f"±{math.degrees(t.angle_rad):g}°",
                  f"±{math.degrees(proposal.reach_rad):.1f}° ({binding})")
    table.add_row(_torque_label(t), f"{t.torque_nm * NMM_PER_NM:g} N mm", f"{proposal.torque_nm * NMM_PER_NM:.3g} N mm")
    peak, at = _peak(proposal)
    table.add_row("peak torque", "", f"{peak:.3g} N mm at {at:.0f}°")
    table.add_row("torque at the range end", "", f"{_end_torque_nmm(proposal):.3g} N mm")
    table.add_row("pouch footprint along the axis", f"≤ {t.max_width_m / M_PER_MM:g} mm",
                  f"{_mm(proposal.width_m + 2 * t.seal_margin_m):g} mm")
    table.add_row("pouch length × width (interior)", "", f"{_mm(proposal.length_m):g} × {_mm(proposal.width_m):g} mm")
    table.add_row("gap", "" if t.gap_m is None else f"{_mm(t.gap_m):g} mm", f"{_mm(proposal.gap_m):g} mm")
    table.add_row("model, pouch offset h", "",
                  f"{t.model.replace('_', ' ')}, {t.offsets_m[0] / M_PER_MM:.3g} / {t.offsets_m[1] / M_PER_MM:.3g} mm")
    return table


def print_proposal(console: Console, proposal: JointProposal, errors: Console) -> None:
    """The table and the model it rests on on ``console``; what cannot be met and why on ``errors``."""
    console.print(proposal_table(proposal))
    for line in verdict_lines(proposal):
        errors.print(f"[bold yellow]{line}[/]", highlight=False)
    if not proposal.unmet:
        console.print("[green]every target met[/]")
    console.print(
        f"[dim]pouch model of docs/model.md §6 (inextensible film; a stretchy film such as Stretchlon pulls "
        f"less); blocked torque with the tension clamped at {FLAT_CLAMP_CONTRACTION:.0%} contraction[/]",
        highlight=False,
    )


def yaml_text(proposal: JointProposal, block: dict[str, Any]) -> str:
    """The joint block as YAML, under comments saying what was asked and what it gives."""
    t = proposal.targets
    torque_at = math.degrees(t.torque_angle_rad)
    header = (
        f"# laminate design-joint: ±{math.degrees(t.angle_rad):g} deg each way, {t.torque_nm * NMM_PER_NM:g} N mm "
        f"{'blocked' if torque_at == 0 else f'at {torque_at:g} deg'} at {t.pressure_pa / PA_PER_KPA:g} kPa, "
        f"pouch <= {t.max_width_m / M_PER_MM:g} mm along the axis\n"
        f"# gives ±{math.degrees(proposal.reach_rad):.1f} deg ({' / '.join(proposal.binding)}), "
        f"{proposal.torque_nm * NMM_PER_NM:.3g} N mm ({t.model}, h {t.offsets_m[0] / M_PER_MM:.3g} mm)"
        + ("" if proposal.met else f"\n# NOT MET: {', '.join(proposal.unmet)} (best attempt)")
        + "\n# paste under a chain link as its `joint:`\n"
    )
    return header + yaml.safe_dump(block, sort_keys=False)
