"""What the reproduction of the thesis's single-joint experiments finds, as typed results.

:func:`kinematics.studies.reproduce.run_reproduction` fills a :class:`Reproduction`;
:mod:`kinematics.studies.claims` reads conclusions off it and :mod:`kinematics.studies.report`
writes them. Every result names its own frequency, gain or case: nothing is read back from a
display label. :meth:`TableRow` is only how a result is shown (a row of ``report.md`` and of
``results.json``). Units: SI, pressure in psi, angles in rad unless a name ends in ``_deg``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from enum import Enum
from typing import Any

from kinematics.sim.floor import FloorResult
from kinematics.sim.joint import JointRun
from kinematics.sim.joint_tasks import DEFAULT_AMPLITUDE_RAD

# --- what the thesis reports ----------------------------------------------------------------

THESIS_TABLE3: dict[float, tuple[float, float]] = {  # Hz -> (RMS angle rad, RMS stiffness N m/rad)
    0.25: (0.071, 0.060),
    0.5: (0.137, 0.077),
    1.0: (0.268, 0.134),
    2.0: (0.505, 0.215),
}
THESIS_CH4_RMS_DEG: dict[float, float] = {0.1: 6.5, 2.0: 6.7}  # thesis 4.1.2, hardware
THESIS_FILTER_RMS_DEG = 0.87  # thesis 3.2.2, hardware
THESIS_FILTER_IMPROVEMENT = 0.18  # "approximately 18 % less RMS error" than (15)
# (15)'s error the thesis implies: 0.87 deg is "about 18 % less"
THESIS_DETERMINISTIC_RMS_DEG = THESIS_FILTER_RMS_DEG / (1.0 - THESIS_FILTER_IMPROVEMENT)


@dataclass(frozen=True)
class ReproduceSettings:
    """Every knob of the reproduction; defaults are the report's."""

    amplitude_rad: float = DEFAULT_AMPLITUDE_RAD
    stiffness_nm_per_rad: float = 1.0
    table3_freqs_hz: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)
    settle_s: float = 2.0  # start-up excluded from sine metrics
    periods: int = 4  # sine periods inside the metric window
    step_duration_s: float = 4.0
    ch4_freqs_hz: tuple[float, ...] = (0.1, 2.0)
    ch4_periods: int = 2
    ch4_kp_sweep: tuple[float, ...] = (0.0, 0.03, 0.1, 0.3)  # psi/rad, at the first ch. 4 frequency
    # estimator experiment: top pump swept sinusoidally, bottom pump constant (thesis 3.1)
    sweep_freq_hz: float = 0.1
    sweep_duration_s: float = 30.0
    sweep_v0_mid_v: float = 5.0
    sweep_v0_amp_v: float = 4.0
    sweep_v1_v: float = 5.0
    c0_model_error: float = 0.10  # relative error of c0 in the filter's model, second comparison
    beyond_freqs_hz: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 3.0, 4.0)
    robust_freqs_hz: tuple[float, ...] = (1.0, 2.0)
    model_error: float = 0.10  # relative error of every identified value in the robustness check
    floor_freqs_hz: tuple[float, ...] = (1.0, 2.0, 4.0)
    floor_lead_s: float = 0.5
    floor_periods: int = 2
    floor_coarse_dt_s: float = 0.005
    floor_iterations: int = 6
    seed: int = 0


QUICK_SETTINGS = ReproduceSettings(
    table3_freqs_hz=(0.5, 1.0, 2.0), periods=2, step_duration_s=3.0, ch4_freqs_hz=(0.5, 2.0), ch4_periods=1,
    ch4_kp_sweep=(0.0, 0.03), sweep_freq_hz=0.2, sweep_duration_s=10.0, beyond_freqs_hz=(1.0, 2.0), robust_freqs_hz=(2.0,),
    floor_freqs_hz=(2.0,), floor_periods=1, floor_coarse_dt_s=0.01, floor_iterations=3,
)


@dataclass(frozen=True)
class TableRow:
    """How one result is shown: a label, our values, the thesis's, a note (report and JSON)."""

    label: str
    values: dict[str, float | None]
    thesis: dict[str, float | None] = field(default_factory=dict)
    note: str = ""

    def as_json(self) -> dict[str, Any]:
        return {"case": self.label, "values": self.values, "thesis": self.thesis, "note": self.note}


def hz_label(freq_hz: float) -> str:
    """How a frequency is shown: ``"0.25 Hz"``."""
    return f"{freq_hz:g} Hz"


# --- chapter 3: estimation ------------------------------------------------------------------


@dataclass(frozen=True)
class Calibration:
    """The estimator identified from the calibration sweep (thesis 3.1-3.2)."""

    s_w_rad2: float
    s_v0_v2: float
    s_v1_v2: float
    ct1_v_per_rad: float
    ct2_v: float
    cb1_v_per_rad: float
    cb2_v: float
    s_w_mismatched_rad2: float
    """S_W re-calibrated with c0 off by the settings' model error"""

    @property
    def s_w_deg(self) -> float:
        return math.degrees(math.sqrt(self.s_w_rad2))

    def as_json(self) -> dict[str, float]:
        return {"S_W_rad2": self.s_w_rad2, "S_W_deg": self.s_w_deg, "S_V0_v2": self.s_v0_v2, "S_V1_v2": self.s_v1_v2,
                "ct1": self.ct1_v_per_rad, "ct2": self.ct2_v, "cb1": self.cb1_v_per_rad, "cb2": self.cb2_v,
                "S_W_mismatched_deg": math.degrees(math.sqrt(self.s_w_mismatched_rad2))}


@dataclass(frozen=True)
class EstimatorComparison:
    """The estimators on the open-loop sweep: RMS errors against the true angle, deg."""

    deterministic_rms_deg: float
    filter_rms_deg: float
    mismatched_filter_rms_deg: float
    """the filter with c0 off by ``c0_model_error`` in its motion model"""
    prediction_rms_deg: float
    """the motion model (5) alone"""
    c0_model_error: float
    calibration: Calibration

    @property
    def filter_reduction(self) -> float:
        """How much less error the filter has than (15), as a fraction (negative: more)."""
        return 1.0 - self.filter_rms_deg / self.deterministic_rms_deg

    @property
    def mismatched_reduction(self) -> float:
        return 1.0 - self.mismatched_filter_rms_deg / self.deterministic_rms_deg

    def table_rows(self) -> list[TableRow]:
        thesis = {"rms_deg": THESIS_FILTER_RMS_DEG, "reduction": THESIS_FILTER_IMPROVEMENT}
        return [
            TableRow("deterministic estimate (15)", {"rms_deg": self.deterministic_rms_deg},
                     {"rms_deg": THESIS_DETERMINISTIC_RMS_DEG},
                     "thesis value implied: 0.87 deg is 'about 18 % less' than (15)"),
            TableRow("Bayes filter, Algorithm 1 (model exact)",
                     {"rms_deg": self.filter_rms_deg, "reduction": self.filter_reduction}, dict(thesis)),
            TableRow(f"Bayes filter, c0 off by {self.c0_model_error:+.0%}",
                     {"rms_deg": self.mismatched_filter_rms_deg, "reduction": self.mismatched_reduction}, dict(thesis),
                     "model mismatch of the size a hardware fit of c leaves"),
            TableRow("prediction theta(P) alone (5)", {"rms_deg": self.prediction_rms_deg}, {},
                     "what the filter weighs against the sensor"),
        ]


# --- chapter 4: angle control ---------------------------------------------------------------


@dataclass(frozen=True)
class AngleControlRun:
    """The chapter 4 controller on a sine, with the angle estimate it fed back."""

    freq_hz: float
    feedback: str
    """``deterministic`` (the thesis's (15)) or ``filter`` (Algorithm 1)"""
    rms_deg: float
    estimate_rms_deg: float
    max_abs_deg: float

    @property
    def thesis_rms_deg(self) -> float | None:
        return THESIS_CH4_RMS_DEG.get(self.freq_hz)

    def table_row(self) -> TableRow:
        fed = "estimate (15)" if self.feedback == "deterministic" else "Bayes filter"
        return TableRow(f"{hz_label(self.freq_hz)}, feedback: {fed}",
                        {"rms_deg": self.rms_deg, "est_rms_deg": self.estimate_rms_deg, "max_abs_deg": self.max_abs_deg},
                        {"rms_deg": self.thesis_rms_deg})


@dataclass(frozen=True)
class GainSweepPoint:
    """The chapter 4 controller at one proportional gain."""

    kp_psi_per_rad: float
    freq_hz: float
    rms_deg: float
    max_abs_deg: float

    def table_row(self) -> TableRow:
        return TableRow(f"kp = {self.kp_psi_per_rad:g} psi/rad at {hz_label(self.freq_hz)}",
                        {"rms_deg": self.rms_deg, "max_abs_deg": self.max_abs_deg})


# --- chapter 5: the step and Table 3 --------------------------------------------------------


class StepCase(Enum):
    """The controllers run on the step to [pi/3, 1]."""

    CHAPTER5 = "chapter 5 (hierarchical)"
    NO_ANGLE_DERIVATIVE = "chapter 5 without the angle-derivative term"
    PREVIEW = "preview inverse (beyond)"


@dataclass(frozen=True)
class StepResult:
    case: StepCase
    settling_time_s: float
    """last time outside the 2 deg band"""
    settled: bool
    """inside the band for at least the last SETTLED_HOLD_S of the run"""
    overshoot_rad: float
    final_error_rad: float
    final_stiffness_error: float
    rms_angle_error_rad: float
    saturated_fraction: float

    def table_row(self, note: str) -> TableRow:
        return TableRow(self.case.value, {
            "settling_time_s": self.settling_time_s, "overshoot_rad": self.overshoot_rad,
            "final_error_rad": self.final_error_rad, "final_stiffness_error": self.final_stiffness_error,
            "rms_angle_error_rad": self.rms_angle_error_rad, "saturated_fraction": self.saturated_fraction,
        }, note=note)


@dataclass(frozen=True)
class Table3Row:
    """The chapter 5 controller on one Table 3 sine, and the estimators running alongside."""

    freq_hz: float
    rms_angle_error_rad: float
    rms_stiffness_error: float
    max_voltage_v: float
    deterministic_estimate_deg: float
    filter_estimate_deg: float

    @property
    def thesis_angle_rad(self) -> float | None:
        return THESIS_TABLE3.get(self.freq_hz, (None, None))[0]

    @property
    def thesis_stiffness(self) -> float | None:
        return THESIS_TABLE3.get(self.freq_hz, (None, None))[1]

    def table_row(self) -> TableRow:
        return TableRow(hz_label(self.freq_hz), {
            "rms_angle_error_rad": self.rms_angle_error_rad, "rms_stiffness_error": self.rms_stiffness_error,
            "max_voltage_v": self.max_voltage_v, "det_estimate_deg": self.deterministic_estimate_deg,
            "filter_estimate_deg": self.filter_estimate_deg,
        }, {"rms_angle_error_rad": self.thesis_angle_rad, "rms_stiffness_error": self.thesis_stiffness})


# --- beyond the thesis ----------------------------------------------------------------------


@dataclass(frozen=True)
class PreviewComparison:
    """Chapter 5 and the preview controller on the same sine (the plant they were designed on,
    unless ``robust``)."""

    freq_hz: float
    ch5_angle_rad: float
    ch5_stiffness: float
    preview_angle_rad: float
    preview_stiffness: float
    preview_max_voltage_v: float
    preview_min_voltage_v: float
    preview_saturated_fraction: float
    robust: bool = False
    """run on the plant with every identified value off by the settings' model error"""

    def table_row(self) -> TableRow:
        values: dict[str, float | None] = {"ch5_angle": self.ch5_angle_rad, "ch5_stiffness": self.ch5_stiffness,
                  "preview_angle": self.preview_angle_rad, "preview_stiffness": self.preview_stiffness,
                  "preview_max_voltage_v": self.preview_max_voltage_v}
        if self.robust:
            return TableRow(hz_label(self.freq_hz), {**values, "preview_saturated_fraction": self.preview_saturated_fraction})
        values.update(preview_min_voltage_v=self.preview_min_voltage_v,
                      preview_saturated_fraction=self.preview_saturated_fraction)
        return TableRow(hz_label(self.freq_hz), values, {"rms_angle_error_rad": THESIS_TABLE3.get(self.freq_hz, (None,))[0]})


@dataclass(frozen=True)
class FloorPoint:
    """The voltage-limited floor at one frequency, beside the preview controller on its window."""

    freq_hz: float
    floor_angle_rad: float
    floor_stiffness: float
    preview_same_window_angle_rad: float
    preview_same_window_stiffness: float
    floor_max_voltage_v: float
    floor_min_voltage_v: float
    iterations: int

    def table_row(self) -> TableRow:
        return TableRow(hz_label(self.freq_hz), {
            "floor_angle": self.floor_angle_rad, "floor_stiffness": self.floor_stiffness,
            "preview_same_window_angle": self.preview_same_window_angle_rad,
            "preview_same_window_stiffness": self.preview_same_window_stiffness,
            "floor_max_voltage_v": self.floor_max_voltage_v, "floor_min_voltage_v": self.floor_min_voltage_v,
            "iterations": float(self.iterations),
        })


@dataclass(frozen=True)
class Reproduction:
    settings: ReproduceSettings
    params: dict[str, Any]
    """every physical parameter by docs/model.md symbol (:func:`kinematics.sim.joint_tasks.plant_params`)"""
    estimator: EstimatorComparison
    ch4: tuple[AngleControlRun, ...]
    ch4_kp: tuple[GainSweepPoint, ...]
    step: tuple[StepResult, ...]
    table3: tuple[Table3Row, ...]
    beyond: tuple[PreviewComparison, ...]
    robust: tuple[PreviewComparison, ...]
    floor: tuple[FloorPoint, ...]
    runs: dict[str, JointRun]
    """named runs for the plots"""
    floors: dict[float, FloorResult]
    timings_s: dict[str, float]
    """wall-clock compute time per experiment (bench/simulate.py); never written"""

    def step_result(self, case: StepCase) -> StepResult:
        return next(r for r in self.step if r.case is case)

    def beyond_at(self, freq_hz: float) -> PreviewComparison | None:
        return next((r for r in self.beyond if r.freq_hz == freq_hz), None)


def results_json(rep: Reproduction, step_notes: dict[StepCase, str]) -> dict[str, Any]:
    """``results.json``: the settings, every result as its table rows, the calibration and the
    parameters (no compute times: the written files are byte-identical from run to run)."""
    def rows(results: Any) -> list[dict[str, Any]]:
        return [r.table_row().as_json() for r in results]

    return {
        "settings": asdict(rep.settings),
        "estimator": [r.as_json() for r in rep.estimator.table_rows()], "chapter4": rows(rep.ch4),
        "chapter4_kp_sweep": rows(rep.ch4_kp),
        "step": [r.table_row(step_notes[r.case]).as_json() for r in rep.step], "table3": rows(rep.table3),
        "beyond": rows(rep.beyond), "robust": rows(rep.robust), "floor": rows(rep.floor),
        "calibration": rep.estimator.calibration.as_json(), "params": rep.params,
    }
