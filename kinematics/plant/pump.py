"""Pump and pneumatic channel of one pouch: eqs (18)-(21) in physical form (docs/model.md §5).

State of one pump-channel, ``x = [tau_m (N m), w (rad/s), P_pouch (psi)]``, input the pump
voltage ``V_in`` (V), saturated to [0, 12] V::

    tau_m' = -(R_m/L_m) tau_m - (K_t K_v/L_m) w + (K_t/L_m) V_in    (18, sign of back-EMF fixed)
    w'     = tau_m/J_m - (b_m/J_m) w                                 (18, 1/J_m fixed)
    P'     = (k_p tau_m - P) / (R_f C_f)                              (19)-(20)

The printed (18) has ``+`` on the back-EMF term and ``1`` where ``1/J_m`` belongs, which makes
the pump unstable; this is the standard DC-motor form. Pressure is in psi (see
:mod:`kinematics.plant.pouch`). The two channels are independent (thesis 5.3).

Pressures cannot go below zero: the channel has a constant exhaust to atmosphere and a pump
cannot pull vacuum through its check valves, so after every step the pouch pressure is projected
onto ``P >= 0``. While the pump torque is non-negative this is exactly the linear model (21).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from kinematics.plant.compiled import kernel
from kinematics.plant.constants import V_MAX_V as V_MAX_V  # 12 V supply (thesis 2.2, 5.2)
from laminate.pneumatics.pumps import sustained_pressure_of_gains_psi

V_MIN_V = 0.0  # pump supply floor, V (thesis 5.2: V_in in [0, 12] V)


@dataclass(frozen=True)
class PumpChannelParams:
    """One pump motor plus its channel and pouch. Defaults: thesis Table 2 and ``b_m``.

    ``b_m`` (viscous friction of the motor-pump shaft) is missing from Table 2: **assumption**
    ``b_m = 1 N m s/rad``. It is the one value that makes this model's DC voltage-to-pressure gain
    ``k_p K_t b_m / (R_m b_m + K_t K_v)`` equal 0.2 psi/V, the diagonal entry ``A_p[0,0]`` that the
    thesis measured on its pumps (eq 7); it also gives the pump a 0.6 Hz natural frequency,
    matching the thesis's observation that tracking degrades above 0.5 Hz (Table 3).
    """

    R_m_ohm: float = 1.0  # Table 2: pump (armature) resistance
    L_m_h: float = 0.4  # Table 2: pump inductance, H
    J_m_kg_m2: float = 0.8  # Table 2: pump shaft inertia
    K_t_nm_per_a: float = 2.0  # Table 2: torque constant
    # Table 2 prints rad/(V s); the equation uses it as a back-EMF constant in V s/rad
    # (= K_t in SI units, as here).
    K_v_v_s_per_rad: float = 2.0
    b_m_nms_per_rad: float = 1.0  # assumption, see class docstring
    R_f_ns_per_m5: float = 0.01  # Table 2: channel fluidic resistance, N s/m^5
    C_f_m5_per_n: float = 0.08  # Table 2: channel + pouch fluidic capacitance, m^5/N
    k_p_psi_per_nm: float = 0.5  # Table 2: pump pressure constant, psi/(N m)

    def __post_init__(self) -> None:
        for name in ("R_m_ohm", "L_m_h", "J_m_kg_m2", "K_t_nm_per_a", "R_f_ns_per_m5", "C_f_m5_per_n", "k_p_psi_per_nm"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive")
        if self.K_v_v_s_per_rad < 0 or self.b_m_nms_per_rad < 0:
            raise ValueError("K_v and b_m must be non-negative")

    @property
    def channel_time_constant_s(self) -> float:
        """R_f C_f, s (N s/m^5 times m^5/N)."""
        return self.R_f_ns_per_m5 * self.C_f_m5_per_n

    def as_symbols(self) -> dict[str, float]:
        """Parameters keyed by docs/model.md symbols (ohm, H, kg m^2, N m/A, V s/rad, N m s/rad, s, psi)."""
        return {
            "R_m": self.R_m_ohm,
            "L_m": self.L_m_h,
            "J_m": self.J_m_kg_m2,
            "K_t": self.K_t_nm_per_a,
            "K_v": self.K_v_v_s_per_rad,
            "b_m": self.b_m_nms_per_rad,
            "R_f": self.R_f_ns_per_m5,
            "C_f": self.C_f_m5_per_n,
            "k_p": self.k_p_psi_per_nm,
        }


TABLE2_PUMP = PumpChannelParams()


@kernel
def saturate_voltage(v: float) -> float:
    """Clip a pump voltage to the supply range [0, 12] V. (Compiled; ``.py_func`` is the same
    function interpreted, cheaper to call from Python one scalar at a time.)"""
    return V_MIN_V if v < V_MIN_V else (V_MAX_V if v > V_MAX_V else v)


def continuous_matrices(p: PumpChannelParams) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of eq (21) for state [tau_m, w, P_pouch] and input V_in: x' = A x + B V."""
    rc = p.channel_time_constant_s
    a = np.array(
        [
            [-p.R_m_ohm / p.L_m_h, -p.K_t_nm_per_a * p.K_v_v_s_per_rad / p.L_m_h, 0.0],
            [1.0 / p.J_m_kg_m2, -p.b_m_nms_per_rad / p.J_m_kg_m2, 0.0],
            [p.k_p_psi_per_nm / rc, 0.0, -1.0 / rc],
        ]
    )
    b = np.array([p.K_t_nm_per_a / p.L_m_h, 0.0, 0.0])
    return a, b


def derivative(p: PumpChannelParams, x: np.ndarray, v_in_v: float) -> np.ndarray:
    """x' of eq (21) (linear; the P >= 0 projection is applied by the discrete stepper)."""
    a, b = continuous_matrices(p)
    return a @ np.asarray(x, dtype=float) + b * v_in_v


def dc_gain_psi_per_v(p: PumpChannelParams) -> float:
    """Steady-state pouch pressure per volt: k_p K_t b_m / (R_m b_m + K_t K_v), psi/V."""
    return p.k_p_psi_per_nm * p.K_t_nm_per_a * p.b_m_nms_per_rad / (
        p.R_m_ohm * p.b_m_nms_per_rad + p.K_t_nm_per_a * p.K_v_v_s_per_rad
    )


def sustained_pressure_psi(channels: tuple[PumpChannelParams, ...]) -> float:
    """The most pressure every one of ``channels`` sustains: the weakest DC gain at the 12 V
    supply, psi (a joint's p_max, both its pouches planned within it)."""
    return sustained_pressure_of_gains_psi([dc_gain_psi_per_v(c) for c in channels])  # laminate.pneumatics.pumps: check's number


def steady_state(p: PumpChannelParams, v_in_v: float) -> np.ndarray:
    """Equilibrium [tau_m, w, P] at constant voltage (V); P clipped at zero."""
    a, b = continuous_matrices(p)
    x = -np.linalg.solve(a, b * v_in_v)
    x[2] = max(x[2], 0.0)
    return x


def steady_state_voltage(p: PumpChannelParams, p_psi: float) -> float:
    """Voltage (unsaturated) that holds pouch pressure ``p_psi`` in steady state, V."""
    return p_psi / dc_gain_psi_per_v(p)


@dataclass(frozen=True)
class PumpModes:
    """Poles of one pump-channel: the pump's second-order pair and the channel's real pole."""

    pump_natural_frequency_rad_s: float
    pump_damping_ratio: float
    channel_time_constant_s: float
    poles_rad_s: tuple[complex, complex, complex]


def modes(p: PumpChannelParams) -> PumpModes:
    """Analytic poles: s^2 + (R_m/L_m + b_m/J_m) s + (R_m b_m + K_t K_v)/(L_m J_m) and -1/(R_f C_f)."""
    a1 = p.R_m_ohm / p.L_m_h + p.b_m_nms_per_rad / p.J_m_kg_m2
    a0 = (p.R_m_ohm * p.b_m_nms_per_rad + p.K_t_nm_per_a * p.K_v_v_s_per_rad) / (p.L_m_h * p.J_m_kg_m2)
    wn = math.sqrt(a0)
    zeta = a1 / (2.0 * wn)
    disc = complex(a1 * a1 - 4.0 * a0) ** 0.5
    s1, s2 = (-a1 + disc) / 2.0, (-a1 - disc) / 2.0
    tc = p.channel_time_constant_s
    return PumpModes(wn, zeta, tc, (s1, s2, complex(-1.0 / tc)))


@dataclass(frozen=True)
class DiscretePumpChannel:
    """Exact zero-order-hold discretisation of eq (21) over ``dt_s``: x+ = Ad x + Bd V, as the
    arrays :func:`zoh_step` reads."""

    dt_s: float
    ad: np.ndarray
    """3 x 3"""
    bd: np.ndarray
    """3"""


def discretize(p: PumpChannelParams, dt_s: float) -> DiscretePumpChannel:
    """Exact ZOH via the block matrix exponential expm([[A, B], [0, 0]] dt)."""
    if dt_s <= 0:
        raise ValueError("dt_s must be positive")
    a, b = continuous_matrices(p)
    m = np.zeros((4, 4))
    m[:3, :3] = a
    m[:3, 3] = b
    e = scipy.linalg.expm(m * dt_s)
    return DiscretePumpChannel(dt_s, np.ascontiguousarray(e[:3, :3]), np.ascontiguousarray(e[:3, 3]))


@kernel
def zoh_step(ad: np.ndarray, bd: np.ndarray, tau_nm: float, w_rad_s: float, p_psi: float,
             v_in_v: float) -> tuple[float, float, float]:
    """One ZOH step of eq (21) (``ad``, ``bd`` of :func:`discretize`) with the voltage saturated to
    [0, 12] V and the pouch pressure kept >= 0: (motor torque N m, speed rad/s, pressure psi).
    The one pump-channel step of both simulators."""
    v = saturate_voltage(v_in_v)
    t = ad[0, 0] * tau_nm + ad[0, 1] * w_rad_s + ad[0, 2] * p_psi + bd[0] * v
    w = ad[1, 0] * tau_nm + ad[1, 1] * w_rad_s + ad[1, 2] * p_psi + bd[1] * v
    pp = ad[2, 0] * tau_nm + ad[2, 1] * w_rad_s + ad[2, 2] * p_psi + bd[2] * v
    return t, w, (pp if pp > 0.0 else 0.0)


def step(d: DiscretePumpChannel, tau_nm: float, w_rad_s: float, p_psi: float, v_in_v: float) -> tuple[float, float, float]:
    """One ZOH step of ``d`` (:func:`zoh_step`)."""
    return zoh_step(d.ad, d.bd, tau_nm, w_rad_s, p_psi, v_in_v)


def identify_pump_map(
    channels: tuple[PumpChannelParams, PumpChannelParams], step_v: float = 0.3
) -> np.ndarray:
    """Eq (7) identified on the model as the thesis did on hardware (thesis 2.2).

    Sweeps both voltages over [0, 12] V in ``step_v`` increments, takes each channel's
    steady-state pressure, and fits ``P_ss = A_p V`` by least squares. Returns A_p, psi/V.
    With independent linear channels this is diag(DC gains); the thesis hardware showed a
    small coupling (off-diagonal 0.04) that Table 2's model cannot have.
    """
    grid = np.arange(0.0, V_MAX_V + 1e-9, step_v)
    v0, v1 = np.meshgrid(grid, grid, indexing="ij")
    volts = np.column_stack([v0.ravel(), v1.ravel()])
    gains = np.array([dc_gain_psi_per_v(c) for c in channels])
    pressures = np.maximum(volts * gains, 0.0)
    a_t, *_ = np.linalg.lstsq(volts, pressures, rcond=None)
    return np.round(a_t.T, 12)  # drop least-squares round-off (1e-17) from the exact zeros


def frequency_response(p: PumpChannelParams, freq_hz: float) -> complex:
    """Voltage-to-pouch-pressure transfer function G(j 2 pi f) of eq (21), psi/V."""
    a, b = continuous_matrices(p)
    s = 2j * math.pi * freq_hz
    x = np.linalg.solve(s * np.eye(3) - a, b.astype(complex))
    return complex(x[2])
