"""The conclusions the reproduction draws, read off its numbers: one enum per kind of claim, and
:func:`claims_of` that decides each. ``report.md`` says them (:mod:`kinematics.studies.report`)
and the tests check them, so no sentence is tested and no sentence can say what the numbers do
not.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from kinematics.control.controllers import AngleGains
from kinematics.plant.pouch import THESIS_A_P_PSI_PER_V
from kinematics.plant.pump import V_MAX_V, V_MIN_V, PumpChannelParams, dc_gain_psi_per_v, frequency_response, modes
from kinematics.studies.results import (
    THESIS_FILTER_IMPROVEMENT,
    THESIS_TABLE3,
    FloorPoint,
    Reproduction,
    StepCase,
)

# Below this an RMS angle error (rad) is called "near zero": 1e-3 rad = 0.06 deg, under the
# sensors' hysteresis (0.01 rad) and far under any thesis figure.
NEGLIGIBLE_ANGLE_RAD = 1e-3
# Below this an RMS stiffness error (N m/rad) is called "near zero": a thousandth of k_des = 1.
NEGLIGIBLE_STIFFNESS_NM_PER_RAD = 1e-3
PUMP_SYMBOLS = ("R_m", "L_m", "J_m", "K_t", "K_v", "b_m", "R_f", "C_f", "k_p")  # per channel in the params
# A damping ratio under this makes the link "lightly damped".
LIGHT_DAMPING_RATIO = 0.1
# The preview controller "tracks better" than chapter 5 below this fraction of its error, and has
# "lost its margin" to model error above this multiple of its nominal error.
BETTER_FRACTION = 0.5
MARGIN_LOST_FACTOR = 10.0
# Table 3: "much lower" than the thesis below this fraction of its errors.
MUCH_LOWER_FRACTION = 0.5
# The floor is "small" against chapter 5 below this fraction of its error.
SMALL_FLOOR_FRACTION = 0.1


class Trend(Enum):
    HOLDS = "holds"
    BROKEN = "does not hold"


class FilterVsDeterministic(Enum):
    """Algorithm 1 against (15) on the sweep, and against the thesis's 18 %."""

    BEATS_BY_MORE_THAN_THESIS = "beats (15) by more than the thesis's reduction"
    BEATS_BY_LESS_THAN_THESIS = "beats (15) by less than the thesis's reduction"
    DOES_NOT_BEAT = "does not beat (15)"


class Change(Enum):
    SHRINKS = "shrinks"
    GROWS = "grows"


class Side(Enum):
    BELOW = "below"
    ABOVE = "above"


class DynamicFilter(Enum):
    """The static-model filter against (15) over the chapter 5 sines."""

    WINS_EVERYWHERE = "wins at every frequency"
    LOSES_EVERYWHERE = "loses at every frequency"
    MIXED = "wins at some frequencies, loses at others"


class Level(Enum):
    """Our Table 3 errors against the thesis's."""

    MUCH_LOWER = "much lower"
    HIGHER = "higher"
    SAME_ORDER = "of the same order"
    NOT_COMPARED = "no thesis value at these frequencies"


class Outcome(Enum):
    SETTLES = "settles"
    DOES_NOT_SETTLE = "does not settle"


class Versus(Enum):
    """Chapter 4 against the thesis's hardware figures."""

    NOT_REACHED = "not reached"
    MATCHED = "matched or beaten"
    NOT_COMPARED = "no thesis figure at these frequencies"


class Robustness(Enum):
    """The preview controller against chapter 5 when the plant is not its model."""

    BETTER_BUT_MARGIN_LOST = "still better, most of its margin lost"
    BETTER = "still better"
    ADVANTAGE_LOST = "loses its advantage"


class Floor(Enum):
    NEAR_ZERO_INSIDE_LIMITS = "near zero with the voltages inside the supply range"
    NEAR_ZERO_AT_LIMIT = "near zero only with a pump at its limit"
    REACHES = "not near zero"
    NOT_RUN = "not computed"


@dataclass(frozen=True)
class PlantFacts:
    """What the plant's parameters say about it (the report's Plant section)."""

    pump: PumpChannelParams
    natural_frequency_rad_s: float
    damping_ratio: float
    channel_time_constant_s: float
    gain_peak: float
    """largest |G(j w)| over 0.01-5 Hz against the DC gain"""
    peak_hz: float
    above_dc_until_hz: float
    gain_at_1hz: float
    k_ref_nm_per_rad: float
    """k_eq with 1 psi in each pouch"""
    b_ref_nms_per_rad: float
    link_damping_ratio: float
    decay_s: float
    """2 J / b_eq, the link's free decay time constant"""

    @property
    def pump_amplifies(self) -> bool:
        """Whether the pump answers more than its DC gain somewhere (its gain peak)."""
        return self.gain_peak > 1.0

    @property
    def lightly_damped(self) -> bool:
        return self.link_damping_ratio < LIGHT_DAMPING_RATIO

    @property
    def dc_gain_is_the_thesis_fit(self) -> bool:
        """Whether the pump's DC gain is the A_p[0,0] the thesis fitted on its hardware (eq 7)."""
        return abs(dc_gain_psi_per_v(self.pump) - THESIS_A_P_PSI_PER_V[0][0]) < 1e-9


def pump_from_params(p: dict) -> PumpChannelParams:
    """Channel 0's pump parameters back from the symbol dictionary."""

    def one(v: float | list[float]) -> float:
        return v[0] if isinstance(v, list) else v

    return PumpChannelParams(*(one(p[k]) for k in PUMP_SYMBOLS))


def plant_facts(params: dict) -> PlantFacts:
    pump = pump_from_params(params)
    md = modes(pump)
    grid = np.linspace(0.01, 5.0, 500)
    ratio = np.array([abs(frequency_response(pump, f)) for f in grid]) / dc_gain_psi_per_v(pump)
    above = np.nonzero(ratio > 1.0)[0]
    b_ref = params["c_b0"] * 1.0 + params["c_b1"] * 1.0  # 1 psi in each pouch: k_eq = c0 + c1
    k_ref = params["c_k0"] * 1.0 + params["c_k1"] * 1.0
    return PlantFacts(
        pump, md.pump_natural_frequency_rad_s, md.pump_damping_ratio, md.channel_time_constant_s,
        gain_peak=float(ratio.max()), peak_hz=float(grid[ratio.argmax()]),
        above_dc_until_hz=float(grid[above[-1]]) if above.size else 0.0,
        gain_at_1hz=abs(frequency_response(pump, 1.0)) / dc_gain_psi_per_v(pump),
        k_ref_nm_per_rad=k_ref, b_ref_nms_per_rad=b_ref,
        link_damping_ratio=b_ref / (2 * math.sqrt(k_ref * params["J_pm"])),
        decay_s=2 * params["J_pm"] / b_ref if b_ref > 0 else math.inf,
    )


@dataclass(frozen=True)
class Claims:
    """Every conclusion of the report, with the numbers it rests on."""

    thesis_beaten: bool
    """the preview controller under both chapter 5 and the thesis at every beyond frequency"""
    table3_trend: Trend
    table3_growth_per_octave: float | None
    thesis_growth_per_octave: float | None
    table3_level: Level
    stiffness_error_max: float
    stiffness_near_zero: bool
    symmetric_plant: bool
    """c0 = c1 and identical channels: why the stiffness error cancels"""
    step: Outcome
    step_without_angle_derivative: Outcome
    filter_vs_deterministic: FilterVsDeterministic
    filter_error_less: bool
    """the filter's error below (15)'s on the sweep"""
    mismatched_filter_error_less: bool
    mismatch_effect: Change
    mismatched_vs_thesis: Side
    dynamic_filter: DynamicFilter
    filter_wins_hz: tuple[float, ...]
    filter_loses_hz: tuple[float, ...]
    larger_gains_worse: bool
    """the chapter 4 gain sweep: some gain above the default has a larger error"""
    end_stop_overshoot_deg: float | None
    """how far past the joint limit the chapter 4 runs swing, deg (None: they stay inside)"""
    chapter4_vs_thesis: Versus
    chapter4_met_hz: tuple[float, ...]
    preview_near_zero: bool
    preview_saturates: bool
    """a pump saturated in some step of the 1 Hz or 2 Hz preview runs"""
    robustness: Robustness
    floor: Floor
    floor_worst_rad: float | None
    voltage_limits_bind: bool
    """False: the floor is small against chapter 5 with the voltages strictly inside the supply"""
    plant: PlantFacts


def _growth_per_octave(points: list[tuple[float, float]]) -> float | None:
    """The error ratio per doubling of frequency between the first and last (Hz, error) point."""
    if len(points) < 2 or not points[-1][0] > points[0][0]:
        return None
    (f0, e0), (f1, e1) = points[0], points[-1]
    return (e1 / e0) ** (1 / math.log2(f1 / f0))


def _inside_supply(points: tuple[FloorPoint, ...]) -> bool:
    """Whether every floor's voltages stayed strictly inside the supply range."""
    return all(r.floor_min_voltage_v > V_MIN_V + 1e-6 and r.floor_max_voltage_v < V_MAX_V - 1e-6 for r in points)


def _estimation_claims(rep: Reproduction) -> dict:
    e = rep.estimator
    red, red_w = e.filter_reduction, e.mismatched_reduction
    if red > 0:
        verdict = (FilterVsDeterministic.BEATS_BY_MORE_THAN_THESIS if red > THESIS_FILTER_IMPROVEMENT
                   else FilterVsDeterministic.BEATS_BY_LESS_THAN_THESIS)
    else:
        verdict = FilterVsDeterministic.DOES_NOT_BEAT
    loses = tuple(r.freq_hz for r in rep.table3 if r.filter_estimate_deg > r.deterministic_estimate_deg)
    wins = tuple(r.freq_hz for r in rep.table3 if r.freq_hz not in loses)
    dynamic = (DynamicFilter.WINS_EVERYWHERE if not loses else DynamicFilter.LOSES_EVERYWHERE if not wins
               else DynamicFilter.MIXED)
    return dict(filter_vs_deterministic=verdict, filter_error_less=red >= 0,
                mismatched_filter_error_less=red_w >= 0, mismatch_effect=Change.SHRINKS if red_w < red else Change.GROWS,
                mismatched_vs_thesis=Side.BELOW if red_w < THESIS_FILTER_IMPROVEMENT else Side.ABOVE,
                dynamic_filter=dynamic, filter_wins_hz=wins, filter_loses_hz=loses)


def _chapter4_claims(rep: Reproduction) -> dict:
    kp0 = AngleGains().kp_psi_per_rad
    at_default = next((r.rms_deg for r in rep.ch4_kp if r.kp_psi_per_rad == kp0), None)
    higher = [r.rms_deg for r in rep.ch4_kp if r.kp_psi_per_rad > kp0]
    limit_deg = math.degrees(min(abs(rep.params["theta_min"]), abs(rep.params["theta_max"])))
    peak = max(r.max_abs_deg for r in rep.ch4 + rep.ch4_kp)
    compared = [(r, thesis_deg) for r in rep.ch4 if (thesis_deg := r.thesis_rms_deg) is not None]
    if not compared:
        versus = Versus.NOT_COMPARED
    elif all(r.rms_deg > thesis_deg for r, thesis_deg in compared):
        versus = Versus.NOT_REACHED
    else:
        versus = Versus.MATCHED
    met = tuple(sorted({r.freq_hz for r, thesis_deg in compared if r.rms_deg <= thesis_deg}))
    return dict(larger_gains_worse=at_default is not None and bool(higher) and max(higher) > at_default,
                end_stop_overshoot_deg=peak - limit_deg if peak >= limit_deg else None,
                chapter4_vs_thesis=versus, chapter4_met_hz=met)


def _table3_claims(rep: Reproduction) -> dict:
    t3, p = rep.table3, rep.params
    trend = all(a.rms_angle_error_rad < b.rms_angle_error_rad for a, b in itertools.pairwise(t3))
    growth = _growth_per_octave([(r.freq_hz, r.rms_angle_error_rad) for r in t3]) if t3[0].rms_angle_error_rad > 0 else None
    thesis = [(r.freq_hz, r.thesis_angle_rad) for r in t3 if r.thesis_angle_rad is not None]
    compared = [(r.rms_angle_error_rad, r.thesis_angle_rad) for r in t3 if r.thesis_angle_rad is not None]
    if compared and all(ours < MUCH_LOWER_FRACTION * th for ours, th in compared):
        level = Level.MUCH_LOWER
    elif compared and all(ours > th for ours, th in compared):
        level = Level.HIGHER
    else:
        level = Level.SAME_ORDER if compared else Level.NOT_COMPARED
    k_err = max(r.rms_stiffness_error for r in t3)
    return dict(table3_trend=Trend.HOLDS if trend else Trend.BROKEN, table3_growth_per_octave=growth,
                thesis_growth_per_octave=_growth_per_octave(thesis) if growth is not None and len(thesis) > 1 else None,
                table3_level=level, stiffness_error_max=k_err, stiffness_near_zero=k_err < NEGLIGIBLE_STIFFNESS_NM_PER_RAD,
                symmetric_plant=p["c_k0"] == p["c_k1"] and not any(isinstance(p[k], list) for k in PUMP_SYMBOLS))


def _beyond_claims(rep: Reproduction) -> dict:
    nominal = {r.freq_hz: r.preview_angle_rad for r in rep.beyond}
    better = all(r.preview_angle_rad < BETTER_FRACTION * r.ch5_angle_rad for r in rep.robust)
    lost = all(r.preview_angle_rad > MARGIN_LOST_FACTOR * nominal.get(r.freq_hz, math.inf) for r in rep.robust)
    shown = [r for r in (rep.beyond_at(1.0), rep.beyond_at(2.0)) if r is not None]
    worst = max((r.floor_angle_rad for r in rep.floor), default=None)
    if worst is None:
        floor = Floor.NOT_RUN
    elif worst < NEGLIGIBLE_ANGLE_RAD:
        floor = Floor.NEAR_ZERO_INSIDE_LIMITS if _inside_supply(rep.floor) else Floor.NEAR_ZERO_AT_LIMIT
    else:
        floor = Floor.REACHES
    ch5 = {r.freq_hz: r.ch5_angle_rad for r in rep.beyond}
    small = all(r.floor_angle_rad < SMALL_FLOOR_FRACTION * ch5.get(r.freq_hz, THESIS_TABLE3.get(r.freq_hz, (math.inf,))[0])
                for r in rep.floor)
    return dict(
        thesis_beaten=bool(rep.beyond) and all(
            r.preview_angle_rad < min(r.ch5_angle_rad, THESIS_TABLE3.get(r.freq_hz, (None,))[0] or math.inf)
            for r in rep.beyond),
        preview_near_zero=all(v < NEGLIGIBLE_ANGLE_RAD for v in nominal.values()),
        preview_saturates=max((r.preview_saturated_fraction for r in shown), default=0.0) != 0,
        robustness=(Robustness.BETTER_BUT_MARGIN_LOST if better and lost else Robustness.BETTER if better
                    else Robustness.ADVANTAGE_LOST),
        floor=floor, floor_worst_rad=worst, voltage_limits_bind=not (_inside_supply(rep.floor) and small))


def claims_of(rep: Reproduction) -> Claims:
    """Every claim of the report, decided from ``rep``'s numbers."""
    step = rep.step_result(StepCase.CHAPTER5)
    no_kd = rep.step_result(StepCase.NO_ANGLE_DERIVATIVE)
    return Claims(
        step=Outcome.SETTLES if step.settled else Outcome.DOES_NOT_SETTLE,
        step_without_angle_derivative=Outcome.SETTLES if no_kd.settled else Outcome.DOES_NOT_SETTLE,
        plant=plant_facts(rep.params),
        **_estimation_claims(rep), **_chapter4_claims(rep), **_table3_claims(rep), **_beyond_claims(rep),
    )
