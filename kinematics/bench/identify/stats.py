"""Standard errors of least-squares fits: the covariance s^2 (J^T J)^-1 at the optimum."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Estimate:
    """A fitted value and its standard error (in the value's unit)."""

    value: float
    stderr: float

    def as_dict(self, digits: int = 6) -> dict[str, float | None]:
        rel = lambda x: float(f"{x:.{digits}g}") if math.isfinite(x) else None  # noqa: E731
        return {"value": rel(self.value), "stderr": rel(self.stderr)}


def standard_errors(jacobian: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """Per-parameter standard errors (pseudo-inverse, so a parameter the data does not pin down
    gets an infinite error rather than a crash)."""
    m, p = jacobian.shape
    dof = max(m - p, 1)
    s2 = float(residuals @ residuals) / dof
    jtj = jacobian.T @ jacobian
    try:
        cov = np.linalg.inv(jtj) * s2
    except np.linalg.LinAlgError:
        cov = np.linalg.pinv(jtj) * s2
        cov[np.diag_indices(p)] = np.where(np.diag(jtj) > 0, np.diag(cov), np.inf)
    diag = np.diag(cov)
    return np.sqrt(np.where(diag >= 0, diag, np.inf))


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan
