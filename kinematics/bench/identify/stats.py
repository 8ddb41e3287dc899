"""Standard errors of least-squares fits: the covariance s^2 (J^T J)^-1 at the optimum, widened for
the residuals' correlation.

A bench log's residuals are not independent: a model error (a pump map not quite linear, the
link's ringing, the low-pass filter's smoothing) lasts many samples, so n samples carry far fewer
than n independent pieces of evidence. Taking them as independent gave errors 10-20x smaller than
the error on emulated plants. Each fit's variance is multiplied by ``(1 + rho) / (1 - rho)``, rho
the residuals' lag-one autocorrelation in sample order (the variance of a mean of an AR(1)
series: the effective sample count is ``n (1 - rho) / (1 + rho)``)."""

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


MAX_RHO = 0.999  # residuals this correlated count as a thousandth of their number


def correlation_factor(residuals: np.ndarray) -> float:
    """``(1 + rho) / (1 - rho)`` of the residuals' lag-one autocorrelation rho (at least 1)."""
    r = np.asarray(residuals, dtype=float) - float(np.mean(residuals)) if residuals.size else residuals
    denominator = float(r @ r)
    if r.size < 3 or denominator <= 0:
        return 1.0
    rho = min(max(float(r[1:] @ r[:-1]) / denominator, 0.0), MAX_RHO)
    return (1.0 + rho) / (1.0 - rho)


def standard_errors(jacobian: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """Per-parameter standard errors, widened by :func:`correlation_factor` (pseudo-inverse, so a
    parameter the data does not pin down gets an infinite error rather than a crash)."""
    m, p = jacobian.shape
    dof = max(m - p, 1)
    s2 = float(residuals @ residuals) / dof * correlation_factor(residuals)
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
