"""Every fit of ``laminate identify`` for every joint, and the values they give together.

Order: the sensor lines (where a reference channel gives the angle), the static map (ratio, limits
and what the known loads say about the scale), the transients (scale and damping), the pump map
and each channel's dynamics. The stiffness scale of the static map and of the transients are
combined by their variances (in log, each estimate's relative error), so whichever the data pins
down better decides it; so is the damping's sum ``c_b0 + c_b1``, which the static map sees
against the stiffness (the sweeps' rate) and the transients in the ringing's decay. The split of
the damping between the pouches is not identified (:mod:`.dynamic`): the values hold the sum
alone (``c_b_sum_nms_per_rad_psi``), which ``--write`` writes at the design's split.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinematics.bench.experiment import PART_ENDS_S, PARTS
from kinematics.bench.identify.data import Segment, segment_of
from kinematics.bench.identify.dynamic import DynamicFit, fit_dynamic
from kinematics.bench.identify.pump import ChannelFit, PumpMapFit, fit_channel, fit_pump_map
from kinematics.bench.identify.sensors import SensorFit, fit_sensors
from kinematics.bench.identify.static import StaticFit, fit_static
from kinematics.bench.identify.stats import Estimate
from kinematics.bench.log import Log
from kinematics.bench.model import BenchModel
from kinematics.plant.pump import TABLE2_PUMP, dc_gain_psi_per_v, modes

DEG = 180.0 / math.pi
EXTRAPOLATION_DEG = 5.0
"""A limit fitted further than this beyond every angle the quasi-static samples reached is an
extrapolation of (5): reported, not written."""


@dataclass(frozen=True)
class Coverage:
    """How much of a joint's range the quasi-static data saw (deg)."""

    observed_deg: tuple[float, float]
    """the lowest and highest angle of the samples the static map was fitted to"""
    fraction: float
    """of the fitted range"""
    extrapolated: tuple[str, ...]
    """the limits (``theta_min_deg``, ``theta_max_deg``) fitted beyond :data:`EXTRAPOLATION_DEG` of what was seen"""

    def as_dict(self) -> dict:
        return {"observed_deg": [round(v, 3) for v in self.observed_deg], "fraction_of_range": round(self.fraction, 4),
                "extrapolated": list(self.extrapolated)}


def coverage_of(static: StaticFit) -> Coverage:
    seen = static.data[0] * DEG
    lo, hi = float(seen.min()), float(seen.max())
    fitted_lo, fitted_hi = static.theta_min_rad.value * DEG, static.theta_max_rad.value * DEG
    out = tuple(key for key, beyond in (("theta_min_deg", lo - fitted_lo), ("theta_max_deg", fitted_hi - hi))
                if beyond > EXTRAPOLATION_DEG)
    return Coverage((lo, hi), (hi - lo) / max(fitted_hi - fitted_lo, 1e-9), out)


def program_parts(log: Log) -> dict[str, float]:
    """The share of each part of the identification program (at its 60 s pace) a log holds: a run
    stopped early (a safety stop) holds the parts before it."""
    end = float(log.t_s[-1]) if log.t_s.size else 0.0
    starts = (0.0, *PART_ENDS_S[:-1])
    return {name: round(min(max((end - a) / (b - a), 0.0), 1.0), 3)
            for name, a, b in zip(PARTS, starts, PART_ENDS_S, strict=True)}


@dataclass(frozen=True)
class JointIdentification:
    name: str
    sensors: SensorFit | None
    static: StaticFit
    dynamic: DynamicFit | None
    pump_map: PumpMapFit | None
    channels: tuple[ChannelFit, ChannelFit]
    values: dict[str, Estimate]
    """the identified: block's keys (c_k0_nm_per_rad_psi, ..., theta_max_deg), the damping as its
    sum ``c_b_sum_nms_per_rad_psi``"""
    coverage: Coverage
    damping_share0: float = 0.5
    """the design's c_b0 / (c_b0 + c_b1): the split ``--write`` gives the identified sum"""


def by_variance(estimates: list[tuple[float, float]]) -> tuple[float, float]:
    """(value, relative error) of positive estimates given as (value, relative error), combined in
    log by their inverse variances; an estimate with no finite positive error counts for nothing
    (all such: the first value, its error infinite). Where they disagree by more than their errors
    say, the error is widened by the Particle Data Group's scale factor ``sqrt(chi^2 / (N - 1))``:
    then one view's model misses something, and which is not known."""
    used = [(v, r) for v, r in estimates if v > 0 and math.isfinite(r) and r > 0]
    if not used:
        return estimates[0][0], math.inf
    w = np.array([1.0 / r**2 for _, r in used])
    logs = np.log([v for v, _ in used])
    log_value = float(w @ logs / w.sum())
    chi2 = float(w @ (logs - log_value) ** 2)
    scale = math.sqrt(chi2 / (len(used) - 1)) if len(used) > 1 else 1.0
    return math.exp(log_value), max(scale, 1.0) / math.sqrt(float(w.sum()))


def _combined_scale(static: StaticFit, dynamic: DynamicFit | None) -> tuple[float, float]:
    """(c0, relative error of c0) from both fits' views of the scale."""
    c0, rel_s = static.c_k0.value, static.c_k0.stderr / static.c_k0.value
    if dynamic is None:
        return c0, rel_s
    return by_variance([(c0, rel_s), (c0 * dynamic.scale.value, dynamic.scale.stderr / dynamic.scale.value)])


def _relative(e: Estimate) -> float:
    return e.stderr / e.value if e.value > 0 else math.inf


def _combined_damping(design_sum: float, static: StaticFit, c0: float, rel0: float,
                      dynamic: DynamicFit | None) -> Estimate:
    """c_b0 + c_b1 from both fits: the static map's factor on the design's damping seen against its
    own stiffness (so scaled to the combined c0), and the transients'."""
    f = static.damping_factor
    views = [(f.value * design_sum * c0 / static.c_k0.value, math.hypot(_relative(f), rel0))]
    if dynamic is not None:
        views.append((dynamic.c_b_sum.value, _relative(dynamic.c_b_sum)))
    value, rel = by_variance(views)
    return Estimate(value, value * rel)


def _pump_start() -> np.ndarray:
    m = modes(TABLE2_PUMP)
    p = TABLE2_PUMP
    return np.log([dc_gain_psi_per_v(p), m.pump_natural_frequency_rad_s, m.pump_damping_ratio,
                   max(p.b_m_nms_per_rad / p.J_m_kg_m2, 1e-3), max(m.channel_time_constant_s, 2e-4)])


def segments_of(model: BenchModel, logs: list[Log]) -> list[Segment]:
    estimators = model.estimators
    dt = model.hardware.sampling_interval_ms * 1e-3
    return [segment_of(log, dt, estimators) for log in logs]


def identify_joint(model: BenchModel, segments: list[Segment], i: int) -> JointIdentification:
    sensors = fit_sensors(segments, i)
    static = fit_static(model, segments, i)
    j = model.joints[i]
    design_sum = j.c_b0_nms_per_rad_psi + j.c_b1_nms_per_rad_psi
    dynamic = fit_dynamic(model, segments, i, static.c_k0.value, static.c_k1.value, static.theta_min_rad.value,
                          static.theta_max_rad.value, static.damping_factor.value * design_sum, static.shape_covariance)
    c0, rel0 = _combined_scale(static, dynamic)
    ratio = static.ratio
    rel1 = math.sqrt(rel0**2 + (ratio.stderr / ratio.value) ** 2)
    values = {
        "c_k0_nm_per_rad_psi": Estimate(c0, c0 * rel0),
        "c_k1_nm_per_rad_psi": Estimate(c0 * ratio.value, c0 * ratio.value * rel1),
        "theta_min_deg": Estimate(static.theta_min_rad.value * DEG, static.theta_min_rad.stderr * DEG),
        "theta_max_deg": Estimate(static.theta_max_rad.value * DEG, static.theta_max_rad.stderr * DEG),
        "c_b_sum_nms_per_rad_psi": _combined_damping(design_sum, static, c0, rel0, dynamic),
    }
    start = _pump_start()
    channels = tuple(fit_channel(segments, i, side, model.hardware.supply_v, start) for side in (0, 1))
    return JointIdentification(model.names[i], sensors, static, dynamic, fit_pump_map(segments, i), channels,  # type: ignore[arg-type]
                               values, coverage_of(static), j.c_b0_nms_per_rad_psi / design_sum if design_sum > 0 else 0.5)


def identify(model: BenchModel, logs: list[Log]) -> list[JointIdentification]:
    segments = segments_of(model, logs)
    return [identify_joint(model, segments, i) for i in range(len(model.names))]


def as_json(results: list[JointIdentification]) -> dict:
    """``{"joints": {name: {key: {value, stderr}}}, "pump": {name: ...}, "sensors": {name: ...},
    "residuals": {name: ...}, "coverage": {name: ...}}``."""
    joints, pump, sensors, residuals, coverage = {}, {}, {}, {}, {}
    for r in results:
        coverage[r.name] = r.coverage.as_dict()
        joints[r.name] = {k: e.as_dict() for k, e in r.values.items()}
        entry: dict = {}
        if r.pump_map is not None:
            entry["a_p_psi_per_v"] = [[Estimate(float(r.pump_map.a_p[i, j]), float(r.pump_map.stderr[i, j])).as_dict()
                                       for j in range(2)] for i in range(2)]
        for side, channel in zip(("top", "bottom"), r.channels, strict=True):
            entry[side] = {k: e.as_dict() for k, e in channel.values().items()}
        pump[r.name] = entry
        if r.sensors is not None:
            sensors[r.name] = {k: e.as_dict() for k, e in r.sensors.values().items()}
        residuals[r.name] = {
            "static_map_rad": r.static.residual_rad, "static_samples": r.static.samples,
            "transients_rad": r.dynamic.residual_rad if r.dynamic else None,
            "transient_windows": r.dynamic.windows if r.dynamic else 0,
            "sensors_v": r.sensors.residual_v if r.sensors else None,
            "pump_map_psi": r.pump_map.residual_psi if r.pump_map else None,
            "pump_dynamics_psi": [c.residual_psi for c in r.channels],
        }
    return {"joints": joints, "pump": pump, "sensors": sensors, "residuals": residuals, "coverage": coverage}


def beyond_geometry(model: BenchModel, results: list[JointIdentification]) -> dict[str, tuple[str, ...]]:
    """The limits each joint was identified past its pouch geometry's stroke (the binding angle of
    :mod:`laminate.joint_physics`, whatever the design's identified values say), by more than the
    fit's 3 standard errors: a pouch cannot turn its joint further, so the fit or the reference
    channel's calibration is off."""
    from laminate.joint_physics import lumped_parameters

    design = model.design
    out: dict[str, tuple[str, ...]] = {}
    for r in results:
        spec = next(j for j in design.joints if j.name == r.name)
        geometry = lumped_parameters(design, spec.model_copy(update={"identified": None}))
        lo, hi = r.values["theta_min_deg"], r.values["theta_max_deg"]
        out[r.name] = tuple(key for key, past in (("theta_min_deg", geometry.theta_min_rad * DEG - lo.value - 3 * lo.stderr),
                                                  ("theta_max_deg", hi.value - 3 * hi.stderr - geometry.theta_max_rad * DEG))
                            if past > 0)
    return out


NO_PUMP = "pump"
"""The flag of a joint :func:`identified_values` leaves out whole: no pump map fitted (the log holds
no plateaus) on a joint without an ``identified:`` block, which one would turn from its layout's
channels to Table 2's pump and channel (:func:`kinematics.sim.design_plant.joint_pumps`)."""


def flagged(model: BenchModel, results: list[JointIdentification]) -> dict[str, tuple[str, ...]]:
    """Per joint, the values ``--write`` leaves out unless forced: limits extrapolated past what the
    sweeps saw (:class:`Coverage`), limits past the pouch geometry's stroke (:func:`beyond_geometry`),
    and :data:`NO_PUMP`."""
    beyond = beyond_geometry(model, results)
    specs = {j.name: j for j in model.design.joints}
    return {r.name: tuple(dict.fromkeys((*r.coverage.extrapolated, *beyond[r.name],
                                         *((NO_PUMP,) if r.pump_map is None and specs[r.name].identified is None else ()))))
            for r in results}


def identified_values(results: list[JointIdentification], skip: dict[str, tuple[str, ...]] | None = None) -> dict[str, dict]:
    """What ``--write`` puts in each joint's ``identified:`` block: every value the data pinned
    down (a finite standard error) but those in ``skip`` (:func:`flagged`), the damping's sum as
    c_b0 and c_b1 at the design's split, the sensor lines and the pump map where they were fitted."""
    out: dict[str, dict] = {}
    for r in results:
        left_out = set((skip or {}).get(r.name, ()))
        if NO_PUMP in left_out:
            continue
        entry: dict = {k: e.value for k, e in r.values.items() if math.isfinite(e.stderr) and k not in left_out}
        if "c_b_sum_nms_per_rad_psi" in entry:  # the sum identified, at the design's split
            total = entry.pop("c_b_sum_nms_per_rad_psi")
            entry["c_b0_nms_per_rad_psi"] = r.damping_share0 * total
            entry["c_b1_nms_per_rad_psi"] = (1 - r.damping_share0) * total
        if r.sensors is not None:
            s = r.sensors
            entry["sensors"] = {"ct1_v_per_rad": s.ct1_v_per_rad.value, "ct2_v": s.ct2_v.value,
                                "cb1_v_per_rad": s.cb1_v_per_rad.value, "cb2_v": s.cb2_v.value, "s_v0_v2": s.s_v0_v2,
                                "s_v1_v2": s.s_v1_v2}
        if r.pump_map is not None:
            entry["pump"] = {
                "a_p_psi_per_v": [[float(v) for v in row] for row in r.pump_map.a_p],
                "natural_frequency_rad_s": float(np.mean([c.natural_frequency_rad_s.value for c in r.channels])),
                "damping_ratio": float(np.mean([c.damping_ratio.value for c in r.channels])),
            }
        out[r.name] = entry
    return out
