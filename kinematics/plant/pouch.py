"""Lumped antagonistic pouch-motor joint: eqs (1)-(6), the steady-state pump map (7) and its
inverse (17), and the chapter 4 feedforward (14) (docs/model.md §2 and §4).

Units. Everything is SI (rad, s, N m, kg m^2) **except pressure, which is in psi throughout
the ``kinematics`` package**: the thesis identifies every pressure map in psi (``A_p`` in
psi/V, ``c_k`` in N m/(rad psi), ``k_p`` in psi/(N m)), so keeping psi avoids a conversion
constant in every equation. Every pressure name ends in ``_psi``;
:data:`laminate.joint_physics.PA_PER_PSI` converts.

Pouch 0 is the top pouch, pouch 1 the bottom. Spring 0 rests at ``theta_max``, spring 1 at
``theta_min``, so inflating pouch 0 drives the joint toward ``theta_max`` (positive angles).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from kinematics.plant.compiled import kernel
from kinematics.plant.constants import STOP_DAMPING_NMS_PER_RAD, STOP_STIFFNESS_NM_PER_RAD
from kinematics.plant.constants import THESIS_A_P_PSI_PER_V as THESIS_A_P_PSI_PER_V

# A quantity of the static model given as one value or as an array of them, computed element-wise.
Q = TypeVar("Q", float, np.ndarray)

# Smallest equivalent stiffness (N m/rad) for which theta_eq (1) is defined; below it both
# pouches are empty, the springs vanish and the equilibrium angle is 0/0.
MIN_STIFFNESS_NM_PER_RAD = 1e-9

# End stops: STOP_STIFFNESS_NM_PER_RAD, STOP_DAMPING_NMS_PER_RAD (kinematics.plant.constants).
# A stop must be much stiffer than the pouch springs it stops, and the Table 2 joint reaches
# k_eq ~ 2.4 N m/rad at 12 V, five times the stop above. **Assumption**: the stop is at least this
# many times the current k_eq (then an overshoot at speed v penetrates ~ v sqrt(J / k_stop), about
# 2 deg at 10 rad/s on the Table 2 joint), and its damping scales with its stiffness, keeping the
# chain stop's relaxation time b/k = 0.2 ms (the contact material does not change with the load).
STOP_TO_POUCH_STIFFNESS_RATIO = 100.0


@dataclass(frozen=True)
class JointParams:
    """Physical parameters of one antagonistic rotary pouch joint.

    Defaults are thesis Table 2 (simulated joint) except the angle limits, which no source gives:
    ``theta_min_rad = -pi/2`` and ``theta_max_rad = +pi/2`` are an **assumption**: the symmetric
    limits of the 180 degree "theoretical maximum rotation" quoted in thesis ch. 1, which admit the
    pi/3 set-point of thesis Fig. 12a (docs/model.md §5).
    """

    c_k0_nm_per_rad_psi: float = 0.5  # Table 2, c_k0: top pouch pressure to stiffness
    c_k1_nm_per_rad_psi: float = 0.5  # Table 2, c_k1: bottom pouch pressure to stiffness
    # Table 2 prints the damping unit as N m s/psi; per radian is the only reading that makes
    # b_eq (3) a rotational damping in N m s/rad.
    c_b0_nms_per_rad_psi: float = 1e-4  # Table 2, c_b0
    c_b1_nms_per_rad_psi: float = 1e-4  # Table 2, c_b1
    theta_min_rad: float = -math.pi / 2  # assumption (see class docstring)
    theta_max_rad: float = math.pi / 2  # assumption (see class docstring)
    inertia_kg_m2: float = 1e-3  # Table 2, J_pm: driven-link inertia
    # where each value came from ("Table 2", "design identified", "assumption", ...)
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not self.theta_min_rad < self.theta_max_rad:
            raise ValueError("theta_min_rad must be less than theta_max_rad")
        if self.c_k0_nm_per_rad_psi <= 0 or self.c_k1_nm_per_rad_psi <= 0:
            raise ValueError("pressure-to-stiffness coefficients must be positive")
        if self.c_b0_nms_per_rad_psi < 0 or self.c_b1_nms_per_rad_psi < 0:
            raise ValueError("pressure-to-damping coefficients must be non-negative")
        if self.inertia_kg_m2 <= 0:
            raise ValueError("inertia must be positive")

    def as_symbols(self) -> dict[str, float]:
        """The parameters keyed by the symbol names of docs/model.md (rad, N m, psi, kg m^2)."""
        return {
            "c_k0": self.c_k0_nm_per_rad_psi,
            "c_k1": self.c_k1_nm_per_rad_psi,
            "c_b0": self.c_b0_nms_per_rad_psi,
            "c_b1": self.c_b1_nms_per_rad_psi,
            "theta_min": self.theta_min_rad,
            "theta_max": self.theta_max_rad,
            "J_pm": self.inertia_kg_m2,
        }


TABLE2_JOINT = JointParams(
    sources={
        "c_k0": "Table 2",
        "c_k1": "Table 2",
        "c_b0": "Table 2",
        "c_b1": "Table 2",
        "J_pm": "Table 2",
        "theta_min": "assumption: -pi/2 (symmetric 180 deg range, thesis ch. 1)",
        "theta_max": "assumption: +pi/2 (symmetric 180 deg range, thesis ch. 1)",
    }
)


def joint_params_from_spec(joint: Any, defaults: JointParams = TABLE2_JOINT) -> JointParams:
    """Joint parameters of a design joint (``laminate.design.spec`` joint object).

    Each value the joint's ``identified`` block gives wins; every other value falls back to
    ``defaults`` (Table 2 and the stated limit assumption). ``sources`` records which is which.
    Geometry-derived values (docs/model.md §6) are a later issue.
    """
    ident = getattr(joint, "identified", None)
    values: dict[str, float] = {
        "c_k0_nm_per_rad_psi": defaults.c_k0_nm_per_rad_psi,
        "c_k1_nm_per_rad_psi": defaults.c_k1_nm_per_rad_psi,
        "c_b0_nms_per_rad_psi": defaults.c_b0_nms_per_rad_psi,
        "c_b1_nms_per_rad_psi": defaults.c_b1_nms_per_rad_psi,
        "theta_min_rad": defaults.theta_min_rad,
        "theta_max_rad": defaults.theta_max_rad,
        "inertia_kg_m2": defaults.inertia_kg_m2,
    }
    sources = {k: f"default ({v})" for k, v in defaults.sources.items()}
    fields = {  # spec field -> (our field, symbol, scale to our unit)
        "c_k0_nm_per_rad_psi": ("c_k0_nm_per_rad_psi", "c_k0", 1.0),
        "c_k1_nm_per_rad_psi": ("c_k1_nm_per_rad_psi", "c_k1", 1.0),
        "c_b0_nms_per_rad_psi": ("c_b0_nms_per_rad_psi", "c_b0", 1.0),
        "c_b1_nms_per_rad_psi": ("c_b1_nms_per_rad_psi", "c_b1", 1.0),
        "theta_min_deg": ("theta_min_rad", "theta_min", math.pi / 180.0),
        "theta_max_deg": ("theta_max_rad", "theta_max", math.pi / 180.0),
        "inertia_kg_m2": ("inertia_kg_m2", "J_pm", 1.0),
    }
    name = getattr(joint, "name", "?")
    for spec_field, (ours, symbol, scale) in fields.items():
        given = getattr(ident, spec_field, None) if ident is not None else None
        if given is not None:
            values[ours] = float(given) * scale
            sources[symbol] = f"design: joint {name!r} identified.{spec_field}"
    return JointParams(**values, sources=sources)


# --- eqs (1)-(6) ---------------------------------------------------------------------------


def pouch_stiffnesses(p: JointParams, p0_psi: float, p1_psi: float) -> tuple[float, float]:
    """Spring constants k_i = c_i P_i of each pouch, N m/rad (assumption 3 of thesis 2.2)."""
    return p.c_k0_nm_per_rad_psi * p0_psi, p.c_k1_nm_per_rad_psi * p1_psi


def equivalent_stiffness(p: JointParams, p0_psi: float, p1_psi: float) -> float:
    """Eqs (2)/(6): k_eq = c0 P0 + c1 P1, N m/rad."""
    return p.c_k0_nm_per_rad_psi * p0_psi + p.c_k1_nm_per_rad_psi * p1_psi


def equivalent_damping(p: JointParams, p0_psi: float, p1_psi: float) -> float:
    """Eq (3) with damping linear in pressure: b_eq = c_b0 P0 + c_b1 P1, N m s/rad."""
    return p.c_b0_nms_per_rad_psi * p0_psi + p.c_b1_nms_per_rad_psi * p1_psi


@kernel
def spring_rest_angle(k0_nm_per_rad: float, k1_nm_per_rad: float, theta_min_rad: float, theta_max_rad: float,
                      passive_k_nm_per_rad: float) -> float:
    """Eqs (1)/(5) from the pouch springs ``k0``, ``k1`` (N m/rad; spring 0 rests at theta_max,
    spring 1 at theta_min) and a passive hinge spring resting at 0: the rest angle, rad. The
    caller checks that some spring is there (:data:`MIN_STIFFNESS_NM_PER_RAD`)."""
    return (k0_nm_per_rad * theta_max_rad + k1_nm_per_rad * theta_min_rad) / (
        k0_nm_per_rad + k1_nm_per_rad + passive_k_nm_per_rad)


def equilibrium_angle(p: JointParams, p0_psi: float, p1_psi: float) -> float:
    """Eqs (1)/(5): the rest angle of the equivalent spring, rad (:func:`spring_rest_angle`).

    With both pouches empty the equilibrium is undefined (0/0); this returns the mid-range angle
    then, so callers never see NaN. Use :func:`has_equilibrium` to tell the cases apart.
    """
    k0 = p.c_k0_nm_per_rad_psi * p0_psi
    k1 = p.c_k1_nm_per_rad_psi * p1_psi
    if k0 + k1 <= MIN_STIFFNESS_NM_PER_RAD:
        return 0.5 * (p.theta_min_rad + p.theta_max_rad)
    return spring_rest_angle(k0, k1, p.theta_min_rad, p.theta_max_rad, 0.0)


def has_equilibrium(p: JointParams, p0_psi: float, p1_psi: float) -> bool:
    """Whether eq (1) is defined (some pouch is pressurised)."""
    return equivalent_stiffness(p, p0_psi, p1_psi) > MIN_STIFFNESS_NM_PER_RAD


def spring_torque(p: JointParams, theta_rad: float, p0_psi: float, p1_psi: float) -> float:
    """Net spring torque on the joint, N m: -k0 (theta - theta_max) - k1 (theta - theta_min).

    Identical to -k_eq (theta - theta_eq) of eq (4) and defined at zero pressure too.
    """
    k0 = p.c_k0_nm_per_rad_psi * p0_psi
    k1 = p.c_k1_nm_per_rad_psi * p1_psi
    return -k0 * (theta_rad - p.theta_max_rad) - k1 * (theta_rad - p.theta_min_rad)


@kernel
def scaled_end_stop(theta_rad: float, theta_min_rad: float, theta_max_rad: float,
                    k_eq_nm_per_rad: float) -> tuple[float, float, float]:
    """The single joint's end stop at ``theta_rad``: (stiffness N m/rad, damping N m s/rad, rest
    angle rad).

    Beyond ``theta_max`` (``theta_min``) a spring-damper resting on that limit, its stiffness the
    larger of :data:`STOP_STIFFNESS_NM_PER_RAD` and :data:`STOP_TO_POUCH_STIFFNESS_RATIO` times the
    pouches' ``k_eq_nm_per_rad``; inside the limits (or on one) ``(0, 0, 0)``.
    """
    if theta_rad > theta_max_rad:
        rest = theta_max_rad
    elif theta_rad < theta_min_rad:
        rest = theta_min_rad
    else:
        return 0.0, 0.0, 0.0
    k = max(STOP_STIFFNESS_NM_PER_RAD, STOP_TO_POUCH_STIFFNESS_RATIO * k_eq_nm_per_rad)
    return k, STOP_DAMPING_NMS_PER_RAD * (k / STOP_STIFFNESS_NM_PER_RAD), rest


def end_stop(p: JointParams, theta_rad: float, k_eq_nm_per_rad: float) -> tuple[float, float, float]:
    """:func:`scaled_end_stop` of joint ``p``."""
    return scaled_end_stop(theta_rad, p.theta_min_rad, p.theta_max_rad, k_eq_nm_per_rad)


def joint_acceleration(
    p: JointParams, theta_rad: float, omega_rad_s: float, p0_psi: float, p1_psi: float,
    external_torque_nm: float = 0.0,
) -> float:
    """Eq (4) with the end stops (:func:`end_stop`) solved for theta'', rad/s^2 (gravity neglected,
    as in thesis 2.1)."""
    b = equivalent_damping(p, p0_psi, p1_psi)
    ks, bs, rest = end_stop(p, theta_rad, equivalent_stiffness(p, p0_psi, p1_psi))
    stop = -ks * (theta_rad - rest) - bs * omega_rad_s
    return (spring_torque(p, theta_rad, p0_psi, p1_psi) - b * omega_rad_s + stop + external_torque_nm) / p.inertia_kg_m2


@kernel
def exact_joint_step(theta_rad: float, omega_rad_s: float, k0_nm_per_rad: float, k1_nm_per_rad: float,
                     b_nms_per_rad: float, theta_min_rad: float, theta_max_rad: float, inertia_kg_m2: float,
                     h_s: float, torque_nm: float) -> tuple[float, float]:
    """Exact solution of J th'' = -k0 (th - th_max) - k1 (th - th_min) - b th' + torque over h:
    (angle rad, rate rad/s) after ``h_s``. The one joint step of the single-joint simulator and
    of everything that linearises it.

    Coefficients are constant over the step; if ``theta_rad`` is beyond a limit the end stop
    (:func:`scaled_end_stop`) acts over the whole step. Uses
    exp(A h) = e^{m h} [C I + S (A - m I)] for the 2x2 companion matrix (m = -c/2; C, S = cos/sin
    or cosh/sinh of the half-discriminant).
    """
    inv_j = 1.0 / inertia_kg_m2
    ks, bs, rest = scaled_end_stop(theta_rad, theta_min_rad, theta_max_rad, k0_nm_per_rad + k1_nm_per_rad)
    a = (k0_nm_per_rad + k1_nm_per_rad + ks) * inv_j
    c = (b_nms_per_rad + bs) * inv_j
    u = (k0_nm_per_rad * theta_max_rad + k1_nm_per_rad * theta_min_rad + ks * rest + torque_nm) * inv_j
    if a * h_s * h_s < 1e-14:
        # (near) zero stiffness: th'' = -c th' + u (free link with damping and constant torque)
        ch = c * h_s
        if ch < 1e-8:
            e1 = h_s * (1.0 - 0.5 * ch)  # (1 - e^{-ch})/c
            e2 = 0.5 * h_s * h_s * (1.0 - ch / 3.0)  # (h - e1)/c
        else:
            e1 = -math.expm1(-ch) / c
            e2 = (h_s - e1) / c
        return theta_rad + omega_rad_s * e1 + u * e2, omega_rad_s * (1.0 - c * e1) + u * e1
    th_eq = u / a
    y = theta_rad - th_eq
    half_c = 0.5 * c
    d2 = half_c * half_c - a  # discriminant / 4
    x = d2 * h_s * h_s
    if abs(x) < 1e-10:
        cc = 1.0 + 0.5 * x
        ss = h_s * (1.0 + x / 6.0)
    elif d2 < 0.0:
        wd = math.sqrt(-d2)
        cc = math.cos(wd * h_s)
        ss = math.sin(wd * h_s) / wd
    else:
        dd = math.sqrt(d2)
        cc = math.cosh(dd * h_s)
        ss = math.sinh(dd * h_s) / dd
    em = math.exp(-half_c * h_s)
    y1 = em * (cc * y + ss * (half_c * y + omega_rad_s))
    w1 = em * (cc * omega_rad_s + ss * (-a * y - half_c * omega_rad_s))
    return th_eq + y1, w1


def joint_step_exact(theta_rad: float, omega_rad_s: float, k0_nm_per_rad: float, k1_nm_per_rad: float,
                     b_nms_per_rad: float, joint: JointParams, h_s: float, torque_nm: float = 0.0) -> tuple[float, float]:
    """:func:`exact_joint_step` of joint ``joint``."""
    return exact_joint_step(theta_rad, omega_rad_s, k0_nm_per_rad, k1_nm_per_rad, b_nms_per_rad, joint.theta_min_rad,
                            joint.theta_max_rad, joint.inertia_kg_m2, h_s, torque_nm)


# --- inverses of the static model -----------------------------------------------------------


def feedforward_top_pressure(p: JointParams, p1_star_psi: float, theta_des_rad: float) -> float:
    """Eq (14): top pressure that puts the equilibrium (5) at ``theta_des`` with P1 = P1*, psi.

    ``theta_des`` must lie strictly inside (theta_min, theta_max); it is clipped to 1e-6 rad
    inside so the result stays finite.
    """
    eps = 1e-6
    th = min(max(theta_des_rad, p.theta_min_rad + eps), p.theta_max_rad - eps)
    return p1_star_psi * p.c_k1_nm_per_rad_psi * (th - p.theta_min_rad) / (
        p.c_k0_nm_per_rad_psi * (p.theta_max_rad - th)
    )


@kernel
def feedforward_pressures(theta_des_rad: Q, k_des_nm_per_rad: Q, c_k0_nm_per_rad_psi: float | Q,
                          c_k1_nm_per_rad_psi: float | Q, theta_min_rad: float | Q,
                          theta_max_rad: float | Q) -> tuple[Q, Q]:
    """Eqs (22)-(23): the pouch pressures (psi) that put the equilibrium (5) at ``theta_des`` with
    stiffness ``k_des``. Scalars or arrays alike. The one feedforward of every controller; call
    ``feedforward_pressures.py_func`` (the same function, interpreted) from Python on scalars."""
    span = theta_max_rad - theta_min_rad
    return (k_des_nm_per_rad * (theta_des_rad - theta_min_rad) / (c_k0_nm_per_rad_psi * span),
            k_des_nm_per_rad * (theta_max_rad - theta_des_rad) / (c_k1_nm_per_rad_psi * span))


@kernel
def torque_stiffness_pressures(theta_rad: float, k_nm_per_rad: float, tau_nm: float, c_k0_nm_per_rad_psi: float,
                               c_k1_nm_per_rad_psi: float, theta_min_rad: float, theta_max_rad: float,
                               p_max_psi: float) -> tuple[float, float, float, float]:
    """(22)-(23) with a torque: the pouch pressures (psi) whose springs exert ``tau_nm`` at
    ``theta_rad`` with stiffness ``k_nm_per_rad``, within ``[0, p_max_psi]``:
    ``P0 = (tau + k a) / (c0 span)``, ``P1 = (k b - tau) / (c1 span)`` (a = theta - theta_min,
    b = theta_max - theta), so k0 (theta_max - theta) + k1 (theta_min - theta) = tau and
    k0 + k1 = k. With ``tau`` 0 this is (22)-(23).

    Both pressures in range bound the stiffness to an interval, into which ``k`` is clipped
    (torque before stiffness); a torque beyond what the pouches give there, ``[-c1 p_max a,
    c0 p_max b]``, is clipped too. Returns (P0, P1, stiffness used, torque used).
    """
    a = max(theta_rad - theta_min_rad, 1e-9)
    b = max(theta_max_rad - theta_rad, 1e-9)
    span = a + b
    tau = min(max(tau_nm, -c_k1_nm_per_rad_psi * p_max_psi * a), c_k0_nm_per_rad_psi * p_max_psi * b)
    lo = max(-tau / a, tau / b, 0.0)
    hi = min((c_k0_nm_per_rad_psi * span * p_max_psi - tau) / a, (c_k1_nm_per_rad_psi * span * p_max_psi + tau) / b)
    k = min(max(k_nm_per_rad, lo), hi) if lo <= hi else 0.5 * (lo + hi)
    p0 = min(max((tau + k * a) / (c_k0_nm_per_rad_psi * span), 0.0), p_max_psi)
    p1 = min(max((k * b - tau) / (c_k1_nm_per_rad_psi * span), 0.0), p_max_psi)
    return p0, p1, k, tau


def torque_range_nm(theta_rad: Q, c_k0_nm_per_rad_psi: float | Q, c_k1_nm_per_rad_psi: float | Q,
                    theta_min_rad: float | Q, theta_max_rad: float | Q, p_max_psi: float | Q) -> tuple[Q, Q]:
    """(least, most) torque the pouch springs exert at ``theta_rad`` with pressures in
    ``[0, p_max_psi]``, N m: the bottom pouch full, the top one full. Arrays alike."""
    return (-c_k1_nm_per_rad_psi * p_max_psi * (theta_rad - theta_min_rad),
            c_k0_nm_per_rad_psi * p_max_psi * (theta_max_rad - theta_rad))


def stiffness_angle_feedforward(p: JointParams, theta_des_rad: Q, k_des_nm_per_rad: Q) -> tuple[Q, Q]:
    """Eqs (22)-(23) for joint ``p`` (:func:`feedforward_pressures`), psi."""
    return feedforward_pressures.py_func(theta_des_rad, k_des_nm_per_rad, p.c_k0_nm_per_rad_psi, p.c_k1_nm_per_rad_psi,
                                         p.theta_min_rad, p.theta_max_rad)


# --- eq (7) and its inverse (17) ------------------------------------------------------------


def pump_map_pressure(a_p_psi_per_v: Any, v_pump_v: Any) -> np.ndarray:
    """Eq (7): steady-state channel pressures P_ss = A_p V_pump, psi."""
    return np.asarray(a_p_psi_per_v, dtype=float) @ np.asarray(v_pump_v, dtype=float)


def pump_map_voltage(a_p_psi_per_v: Any, p_psi: Any) -> np.ndarray:
    """Eq (17): pump voltages V_pump = A_p^-1 P that hold pressures P in steady state, V.

    Not saturated; callers clip to the supply range.
    """
    return np.linalg.solve(np.asarray(a_p_psi_per_v, dtype=float), np.asarray(p_psi, dtype=float))
