"""Eq (4) on the transients after each pump step: the absolute stiffness scale and the damping.

With the ratio c1/c0 and the limits from the static map, each window after a step is simulated
from its measured pressures by the simulator's own joint step
(:func:`kinematics.plant.pouch.exact_joint_step`) with the link inertia from the design's chain
(the single-joint model: the design's inertia) and, for a chain, the torque the other links put
on the joint (gravity and coupling, from the measured motion by ``pin.rnea``) and the film
hinge's passive spring and damper. Fitted: a scale ``s`` on (c0, c1), the damping's sum
``c_b0 + c_b1`` at the design's split, and each window's initial angle and rate. The split is not
fitted: the steps' windows differ too little in their mix of P0 and P1 to tell the two apart
(fitted apart they came out 35-100 % off on emulated plants, each with its error small), so only
the sum is identified and reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from kinematics.bench.identify.data import Segment, lowpass, steps_of
from kinematics.bench.identify.stats import Estimate, rms, standard_errors
from kinematics.bench.model import BenchModel
from kinematics.plant.compiled import kernel
from kinematics.plant.pouch import exact_joint_step

STEP_FRACTION_OF_SUPPLY = 0.05  # a command change this large starts a transient window
WINDOW_S = 2.5
MAX_DAMPING_NMS_PER_RAD_PSI = 1.0
# the scale on the static fit's c0, c1 is searched over this range, on this many log-spaced points
SCALE_GRID = (0.2, 5.0)
SCALE_GRID_POINTS = 161
# windows that come this near a limit (where the end stop acts) or in which a pouch empties
# (where (1) has no equilibrium) are left out
STOP_MARGIN_DEG = 2.0
MIN_PRESSURE_PSI = 0.05
JACOBIAN_STEPS = (1e-4, 1e-3)  # log s, c_b0 + c_b1 in DAMPING_UNIT
DAMPING_UNIT = 1e-4  # the fit's unit of c_b, N m s/(rad psi): Table 2's
PERTURB_RAD = 1e-3  # initial-state perturbations of the linear fit of each window's start
PERTURB_RAD_S = 1e-2
SHAPE_STEP = 1e-3  # on log c1/c0 and on each limit (rad), for the sensitivity to the static map's values
PRESSURE_CUTOFF_HZ = 4.0
"""The windows' pressures are low-passed (zero phase) at this before they drive eq (4): the
measured pressure's noise (the ADC's counts) would otherwise shake the simulated link at its
natural frequency, and the fit damps what the measured link never did (the single joint's damping
came out 1.9x the truth). The pumps' pressure holds nothing near it (Table 2's pump mode is at
0.63 Hz, 40 % off at most 0.75 Hz, the channels' at 200 Hz and beyond); the links ring above it
(the Table 2 joint at 7 Hz, the 3-DOF's faster)."""


@kernel
def simulate_window(theta0: float, omega0: float, p0: np.ndarray, p1: np.ndarray, torque: np.ndarray, c0: float, c1: float,
                    cb0: float, cb1: float, passive_b: float, theta_min: float, theta_max: float, inertia: float,
                    dt: float, out: np.ndarray) -> None:  # pragma: no cover
    """Angles (rad) of one window from (theta0, omega0), at the samples' pressures (psi, held
    at each step's mean), external torque (N m) and passive damping (N m s/rad)."""
    th, w = theta0, omega0
    out[0] = th
    for k in range(p0.shape[0] - 1):
        pa0 = 0.5 * (p0[k] + p0[k + 1])
        pa1 = 0.5 * (p1[k] + p1[k + 1])
        th, w = exact_joint_step(th, w, c0 * pa0, c1 * pa1, cb0 * pa0 + cb1 * pa1 + passive_b, theta_min, theta_max,
                                inertia, dt, torque[k])
        out[k + 1] = th


@dataclass(frozen=True)
class Window:
    theta: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    torque: np.ndarray
    inertia: float
    dt: float
    passive_b: float


@dataclass(frozen=True)
class DynamicFit:
    scale: Estimate
    """on the static fit's c0, c1"""
    c_b_sum: Estimate
    """c_b0 + c_b1, N m s/(rad psi), at the design's split"""
    residual_rad: float
    windows: int
    data: list[tuple[np.ndarray, np.ndarray]]
    """(measured, simulated) angle of each window"""


def windows(model: BenchModel, segments: list[Segment], joint: int) -> list[Window]:
    out = []
    chain, data = model.gravity_chain()
    for seg in segments:
        pressure = lowpass(seg.pressure_psi[:, joint], seg.dt_s, PRESSURE_CUTOFF_HZ)
        for start, end in steps_of(seg, joint, STEP_FRACTION_OF_SUPPLY * model.hardware.supply_v, WINDOW_S):
            rows = slice(start, end)
            p = pressure[rows]
            if chain is None:
                torque, inertia, passive_b = np.zeros(end - start), model.joints[joint].inertia_kg_m2, 0.0
            else:
                q, v, a = (seg.smooth[k][rows].copy() for k in range(3))
                a[:, joint] = 0.0  # its own acceleration is what the window simulates
                torque = -np.array([pin.rnea(chain, data, qk, vk, ak)[joint] for qk, vk, ak in zip(q, v, a, strict=True)])
                torque -= model.actuators.passive_k_nm_per_rad[joint] * q[:, joint]
                inertia = float(np.mean([pin.crba(chain, data, qk)[joint, joint] for qk in q[::10]]))
                passive_b = float(model.actuators.passive_b_nms_per_rad[joint])
            out.append(Window(seg.angle_rad[rows, joint].copy(), p[:, 0].copy(), p[:, 1].copy(), torque, inertia, seg.dt_s,
                              passive_b))
    return out


def _responses(x: np.ndarray, ws: list[Window], c0: float, c1: float, share0: float, theta_min: float, theta_max: float,
               buffers: list[np.ndarray]) -> list[np.ndarray]:
    """Each window's angles at parameters x = (log s, c_b0 + c_b1 in DAMPING_UNIT; ``share0`` of it
    c_b0's), from the initial state that
    fits it best: away from the end stops the response is linear in the initial state, so it is
    the response from the first measured angle at rest plus the least-squares mix of the
    responses to a small change of initial angle and of initial rate."""
    s, cb0, cb1 = math.exp(x[0]), share0 * x[1] * DAMPING_UNIT, (1.0 - share0) * x[1] * DAMPING_UNIT
    out = []
    for w, buf in zip(ws, buffers, strict=True):
        runs = []
        for d_theta, d_omega in ((0.0, 0.0), (PERTURB_RAD, 0.0), (0.0, PERTURB_RAD_S)):
            simulate_window(float(w.theta[0]) + d_theta, d_omega, w.p0, w.p1, w.torque, s * c0, s * c1, cb0, cb1, w.passive_b,
                            theta_min, theta_max, w.inertia, w.dt, buf)
            runs.append(buf.copy())
        base = runs[0]
        free = np.column_stack([(runs[1] - base) / PERTURB_RAD, (runs[2] - base) / PERTURB_RAD_S])
        x0, *_ = np.linalg.lstsq(free, w.theta - base, rcond=None)
        out.append(base + free @ x0)
    return out


def _jacobian(residuals: Callable[[np.ndarray], np.ndarray], x: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Forward differences with fixed steps (the optimizer's own Jacobian is taken with steps
    relative to each parameter, which vanish for one that ends at zero)."""
    out = np.empty((at.size, x.size))
    for k, step in enumerate(JACOBIAN_STEPS):
        shifted = x.copy()
        shifted[k] += step
        out[:, k] = (residuals(shifted) - at) / step
    return out


def fit_dynamic(model: BenchModel, segments: list[Segment], joint: int, c0: float, c1: float, theta_min: float,
                theta_max: float, damping_sum: float | None = None,
                shape_covariance: np.ndarray | None = None) -> DynamicFit | None:
    """None when the logs hold no step of this joint's pumps. The scale is first found on a grid
    at ``damping_sum`` (the static map's, else the design's; the ringing of a lightly damped link
    makes the fit's error many-valleyed in the scale), then refined with the damping.

    The windows take the static map's ratio and limits as given; their errors
    (``shape_covariance``, of log c1/c0, theta_min, theta_max) pass into the scale's and the
    damping's by the fit's sensitivity to them (the Gauss-Newton step ``-J_x^+ J_shape``): on a
    chain, whose windows mostly follow the static map, the scale otherwise came out to 0.5 % with
    errors of 3 %."""
    margin = math.radians(STOP_MARGIN_DEG)
    ws = [w for w in windows(model, segments, joint)
          if w.theta.min() > theta_min + margin and w.theta.max() < theta_max - margin
          and min(w.p0.min(), w.p1.min()) > MIN_PRESSURE_PSI]
    if not ws:
        return None
    j = model.joints[joint]
    buffers = [np.empty(w.theta.size) for w in ws]

    design_sum = j.c_b0_nms_per_rad_psi + j.c_b1_nms_per_rad_psi
    share0 = j.c_b0_nms_per_rad_psi / design_sum if design_sum > 0 else 0.5

    def residuals(x: np.ndarray, shape: tuple[float, float, float] = (c1, theta_min, theta_max)) -> np.ndarray:
        sims = _responses(x, ws, c0, shape[0], share0, shape[1], shape[2], buffers)
        return np.concatenate([sim - w.theta for sim, w in zip(sims, ws, strict=True)])

    b0 = (damping_sum if damping_sum is not None else design_sum) / DAMPING_UNIT
    grid = np.linspace(math.log(SCALE_GRID[0]), math.log(SCALE_GRID[1]), SCALE_GRID_POINTS)
    best = min(grid, key=lambda g: float(np.sum(residuals(np.array([g, b0])) ** 2)))
    lower, upper = np.array([grid[0], 0.0]), np.array([grid[-1], 2.0 * MAX_DAMPING_NMS_PER_RAD_PSI / DAMPING_UNIT])
    x0 = np.clip(np.array([best, b0]), lower + 1e-9, upper - 1e-9)
    # a scalar diff_step is array_like to scipy; its stubs want a sequence
    result = least_squares(residuals, x0, bounds=(lower, upper), diff_step=1e-4)  # type: ignore[arg-type]
    jac = _jacobian(residuals, result.x, result.fun)
    variance = standard_errors(jac, result.fun) ** 2
    if shape_covariance is not None and np.all(np.isfinite(shape_covariance)):
        shifted = [(c1 * math.exp(SHAPE_STEP), theta_min, theta_max), (c1, theta_min + SHAPE_STEP, theta_max),
                   (c1, theta_min, theta_max + SHAPE_STEP)]
        j_shape = np.column_stack([(residuals(result.x, shape) - result.fun) / SHAPE_STEP for shape in shifted])
        sensitivity = -np.linalg.pinv(jac) @ j_shape
        variance = variance + np.diag(sensitivity @ shape_covariance @ sensitivity.T)
    err = np.sqrt(variance)
    s = math.exp(result.x[0])
    sims = _responses(result.x, ws, c0, c1, share0, theta_min, theta_max, buffers)
    return DynamicFit(Estimate(s, s * err[0]), Estimate(float(result.x[1]) * DAMPING_UNIT, err[1] * DAMPING_UNIT),
                      rms(result.fun), len(ws), [(w.theta, sim) for w, sim in zip(ws, sims, strict=True)])
