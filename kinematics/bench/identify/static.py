"""The static map (1)/(5) with everything else the joint feels: c_k0, c_k1, the angle limits and
the damping.

At (near) equilibrium each joint's pouch springs balance the torque the rest of the model asks
for, which the design's chain gives: gravity along the bench's mounting, the links' inertia and
the film hinge's passive spring and damper (the single-joint model: the link's inertia only)::

    c0 P0 (theta_max - theta) + c1 P1 (theta_min - theta) - k_p theta - (f b + b_p) theta' = tau(q, q', q'')

so ``theta = (c0 P0 theta_max + c1 P1 theta_min - tau - (f b + b_p) theta') / (c0 P0 + c1 P1 + k_p)``,
fitted in angle on the low-passed data (:mod:`kinematics.bench.identify.data`). ``b`` is the
design's pouch damping ``c_b0 P0 + c_b1 P1`` and ``f`` a factor on it, fitted: the sweeps move the
joint at up to 0.4 rad/s, where a damping 40 % off the design's puts as much torque on it as the
chain's weight, and the scale would take it up (the 3-DOF's c_k came out 25 % off when the
design's damping was assumed). ``f`` scales both pouches' terms alike: the sweeps see the damping
as one number, the sum at the design's split. Eq (5) alone fixes only the ratio c1/c0 and the
limits; the absolute scale comes from tau and k_p where they are large enough (a chain under
gravity), else from the transients (:mod:`.dynamic`) and its standard error here says how
little the static data knew.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from kinematics.bench.identify.data import Segment
from kinematics.bench.identify.stats import Estimate, combined_stderr, covariance, rms, standard_errors
from kinematics.bench.model import BenchModel

DECIMATE_TO_HZ = 50.0  # the low-passed data holds nothing above 1 Hz
MIN_STIFFNESS_FRACTION = 0.05  # samples with both pouches nearly empty say nothing about (5)
# The static scale is searched within a factor e^3 = 20 of the design's; a fit that ends on that
# bound, or knows the scale to no better than this relative error, leaves it to the transients.
SCALE_RANGE = 3.0
MAX_SCALE_ERROR = 0.5
MAX_DAMPING_FACTOR = 20.0  # on the design's damping


@dataclass(frozen=True)
class StaticFit:
    c_k0: Estimate
    c_k1: Estimate
    theta_min_rad: Estimate
    theta_max_rad: Estimate
    ratio: Estimate
    """c1 / c0"""
    damping_factor: Estimate
    """on the design's pouch damping (both pouches alike); infinite error where the scale is the design's"""
    residual_rad: float
    samples: int
    data: tuple[np.ndarray, np.ndarray]
    """(measured, fitted) angle of the samples used, rad"""
    shape_covariance: np.ndarray
    """3 x 3: the covariance of (log c1/c0, theta_min, theta_max), which the transients take as given"""


@dataclass(frozen=True)
class Loads:
    """What the static fit takes as known, per sample of one joint (N m, N m/rad, N m s/rad)."""

    theta: np.ndarray
    rate: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    torque: np.ndarray
    passive_k: float
    damping: np.ndarray
    """the design's pouch damping c_b0 P0 + c_b1 P1, N m s/rad"""
    passive_b: float


def loads(model: BenchModel, segments: list[Segment], joint: int) -> Loads:
    """The joint's samples and the torque the rest of the model asks of its pouches."""
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("theta", "rate", "p0", "p1", "torque", "damping")}
    j = model.joints[joint]
    chain, data = model.gravity_chain()
    for seg in segments:
        stride = max(1, round(1.0 / (DECIMATE_TO_HZ * seg.dt_s)))
        rows = np.nonzero(seg.quasi_static([joint] if model.single else list(range(len(model.names)))))[0][::stride]
        q, v, a = (seg.smooth[k][rows] for k in range(3))
        p = seg.smooth_pressure[rows, joint]
        if model.single:
            torque = j.inertia_kg_m2 * a[:, joint]
        else:
            torque = np.array([pin.rnea(chain, data, qk, vk, ak)[joint] for qk, vk, ak in zip(q, v, a, strict=True)])
        parts["theta"].append(q[:, joint])
        parts["rate"].append(v[:, joint])
        parts["p0"].append(p[:, 0])
        parts["p1"].append(p[:, 1])
        parts["torque"].append(torque)
        parts["damping"].append(j.c_b0_nms_per_rad_psi * p[:, 0] + j.c_b1_nms_per_rad_psi * p[:, 1])
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    passive = 0.0 if model.single else float(model.actuators.passive_k_nm_per_rad[joint])
    passive_b = 0.0 if model.single else float(model.actuators.passive_b_nms_per_rad[joint])
    return Loads(cat["theta"], cat["rate"], cat["p0"], cat["p1"], cat["torque"], passive, cat["damping"], passive_b)


def predicted(x: np.ndarray, d: Loads) -> np.ndarray:
    """The model's angle at parameters x = (log c0, log c1/c0, theta_min, theta_max, damping factor), rad."""
    c0 = math.exp(x[0])
    c1 = c0 * math.exp(x[1])
    k0, k1 = c0 * d.p0, c1 * d.p1
    return (k0 * x[3] + k1 * x[2] - d.torque - (x[4] * d.damping + d.passive_b) * d.rate) / (k0 + k1 + d.passive_k)


def fit_static(model: BenchModel, segments: list[Segment], joint: int) -> StaticFit:
    j = model.joints[joint]
    d = loads(model, segments, joint)
    k_design = j.c_k0_nm_per_rad_psi * d.p0 + j.c_k1_nm_per_rad_psi * d.p1
    keep = k_design > MIN_STIFFNESS_FRACTION * (k_design.max() if k_design.size else 0.0)
    d = Loads(d.theta[keep], d.rate[keep], d.p0[keep], d.p1[keep], d.torque[keep], d.passive_k, d.damping[keep], d.passive_b)
    if d.theta.size < 20:
        raise ValueError("too few samples with the pouches pressurised for the static map")
    log_c0 = math.log(j.c_k0_nm_per_rad_psi)
    x0 = np.array([log_c0, math.log(j.c_k1_nm_per_rad_psi / j.c_k0_nm_per_rad_psi),
                   min(j.theta_min_rad, float(d.theta.min()) - 0.05), max(j.theta_max_rad, float(d.theta.max()) + 0.05), 1.0])
    lower = np.array([log_c0 - SCALE_RANGE, -np.inf, -math.pi, float(d.theta.max()), 0.0])
    upper = np.array([log_c0 + SCALE_RANGE, np.inf, float(d.theta.min()), math.pi, MAX_DAMPING_FACTOR])
    x0 = np.clip(x0, lower + 1e-6, upper - 1e-6)
    # first with the scale held at the design's (eq (5) alone does not see it), then free
    def shape_residuals(y: np.ndarray) -> np.ndarray:
        return predicted(np.concatenate([[log_c0], y]), d) - d.theta

    def residuals(x: np.ndarray) -> np.ndarray:
        return predicted(x, d) - d.theta

    shape = least_squares(shape_residuals, x0[1:], bounds=(lower[1:], upper[1:]), x_scale=[1.0, 0.1, 0.1, 1.0])
    x1 = np.concatenate([[log_c0], shape.x])
    result = least_squares(residuals, x1, bounds=(lower, upper), x_scale=[1.0, 1.0, 0.1, 0.1, 1.0])
    jac = np.asarray(result.jac)  # dense: least_squares' default
    err = standard_errors(jac, result.fun)
    shape_cov = covariance(jac, result.fun)[1:4, 1:4]
    log_c1_err = combined_stderr(jac, result.fun, np.array([1.0, 1.0, 0.0, 0.0, 0.0]))
    # the single-joint model knows no load but the link's inertia, which the low-passed data
    # hardly excites: what it says of the scale is noise, so the transients alone decide it
    if model.single or abs(result.x[0] - log_c0) > SCALE_RANGE - 1e-3 or not err[0] < MAX_SCALE_ERROR:
        # the known loads do not pin the scale down: keep the design's, with no information (nor
        # on the damping, which the map sees only over the stiffness)
        result, err = shape, np.concatenate([[math.inf], standard_errors(np.asarray(shape.jac), shape.fun)])
        shape_cov = covariance(np.asarray(shape.jac), shape.fun)[0:3, 0:3]
        result.x = x1
        err[4] = math.inf
        log_c1_err = math.inf
    c0 = math.exp(result.x[0])
    ratio = math.exp(result.x[1])
    return StaticFit(Estimate(c0, c0 * err[0]), Estimate(c0 * ratio, c0 * ratio * log_c1_err),
                     Estimate(float(result.x[2]), err[2]), Estimate(float(result.x[3]), err[3]), Estimate(ratio, ratio * err[1]),
                     Estimate(float(result.x[4]), err[4]), rms(result.fun), int(d.theta.size), (d.theta, predicted(result.x, d)),
                     shape_cov)
