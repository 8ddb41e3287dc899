"""Inverse joint design: pouch length, width and gap for an angle range and a torque within the
room available (:func:`propose_joint`), its rounded proposal analysed forward by the same pouch
model (docs/model.md §6) that ``laminate check`` reports. SI units inside; the bounds are mm."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from laminate.design.spec import JointBase, Pouch
from laminate.joint_physics.hinge import PouchGeometry
from laminate.joint_physics.limits import LimitName, angle_limits
from laminate.joint_physics.torque import pouch_torque_nm
from laminate.joint_physics.units import M_PER_MM

if TYPE_CHECKING:
    import numpy as np

    from laminate.design.spec import JointModel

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
    from scipy.optimize import brentq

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
    from scipy.optimize import brentq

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
        def less_reach(x: np.ndarray) -> float:  # x: length
            return -_reach(x[0] * scale, g_lo, targets)

        res = minimize(less_reach, [best[1] / scale],
                       method="Nelder-Mead", bounds=[(max(lo_l, g_lo) / scale, targets.max_length_m / scale)])
        cand = (-res.fun, res.x[0] * scale, g_lo)
    else:
        def less_reach_and_gap(x: np.ndarray) -> float:  # x: length, gap
            return -_reach(x[0] * scale, x[1] * scale, targets)

        res = minimize(less_reach_and_gap, [best[1] / scale, best[2] / scale],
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
        for _ in range(round((l_max_r - l_r) / step) + 1 if l_r <= l_max_r else 0):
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
