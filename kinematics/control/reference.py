"""What a joint is asked to do: desired angle (rad) and stiffness (N m/rad) sampled at the control
instants, and the thesis's two reference shapes (the step of Fig. 12a, the sines of Table 3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Reference:
    """Desired angle (rad) and stiffness (N m/rad) sampled at the control instants (s)."""

    t_s: np.ndarray
    theta_rad: np.ndarray
    k_nm_per_rad: np.ndarray
    label: str = ""

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0]) if self.t_s.size > 1 else 0.0


def _time_grid(duration_s: float, dt_s: float) -> np.ndarray:
    if duration_s <= 0 or dt_s <= 0:
        raise ValueError("duration and time step must be positive")
    n = round(duration_s / dt_s)
    return np.arange(n + 1) * dt_s


def step_reference(duration_s: float, theta_rad: float = math.pi / 3, k_nm_per_rad: float = 1.0,
                   dt_s: float = 1e-3) -> Reference:
    """Constant set-point from t = 0 (thesis Fig. 12a: x_des = [pi/3, 1])."""
    t = _time_grid(duration_s, dt_s)
    return Reference(t, np.full_like(t, theta_rad), np.full_like(t, k_nm_per_rad),
                     f"step to [{theta_rad:.4g} rad, {k_nm_per_rad:.4g} N m/rad]")


def sine_reference(duration_s: float, freq_hz: float, amplitude_rad: float, k_nm_per_rad: float = 1.0,
                   offset_rad: float = 0.0, dt_s: float = 1e-3) -> Reference:
    """theta_des = offset + amplitude sin(2 pi f t), constant stiffness (thesis Table 3)."""
    t = _time_grid(duration_s, dt_s)
    th = offset_rad + amplitude_rad * np.sin(2.0 * math.pi * freq_hz * t)
    return Reference(t, th, np.full_like(t, k_nm_per_rad), f"sine {freq_hz:g} Hz, {amplitude_rad:.4g} rad")
