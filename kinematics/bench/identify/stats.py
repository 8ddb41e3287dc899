"""Standard errors of least-squares fits that allow for the residuals' correlation: the
heteroskedasticity and autocorrelation consistent (HAC, Newey-West) sandwich covariance.

A bench log's residuals are not independent: a model error (a pump map not quite linear, the
link's ringing, the low-pass filter's smoothing) lasts many samples, so n samples carry far fewer
than n independent pieces of evidence; taken as independent, the errors came out 10-20x smaller
than the error on emulated plants. The covariance of the fitted parameters is

    (J^T J)^-1  S  (J^T J)^-1,    S = sum over lags l of w_l (G_l + G_l^T),  G_l = sum_t g_t g_(t-l)^T

with ``g_t = J_t r_t`` each sample's score (``statsmodels``' ``S_hac_simple``, Bartlett weights
``w_l = 1 - l / (L + 1)``), in sample order, and the lag window L from the residuals by Andrews'
(1991) AR(1) plug-in rule for the Bartlett kernel, ``L = 1.1447 (alpha n)^(1/3)`` with
``alpha = 4 rho^2 / ((1 - rho)^2 (1 + rho)^2)``, rho their lag-one autocorrelation: the slower the
residuals wander, the wider the window."""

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


MAX_RHO = 0.999  # a lag-one autocorrelation taken as at most this (the window stays finite)
ANDREWS_BARTLETT = 1.1447  # Andrews (1991), eq (6.2), the Bartlett kernel's constant


def hac_lags(residuals: np.ndarray) -> int:
    """The Bartlett window's highest lag for ``residuals`` (module docstring), at most half their number."""
    r = np.asarray(residuals, dtype=float)
    if r.size < 3:
        return 0
    r = r - float(np.mean(r))
    denominator = float(r @ r)
    rho = min(max(float(r[1:] @ r[:-1]) / denominator, 0.0), MAX_RHO) if denominator > 0 else 0.0
    alpha = 4.0 * rho**2 / ((1.0 - rho) ** 2 * (1.0 + rho) ** 2)
    return min(math.ceil(ANDREWS_BARTLETT * (alpha * r.size) ** (1.0 / 3.0)), r.size // 2)


def covariance(jacobian: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """The HAC covariance of the parameters (module docstring), with the small-sample factor
    n / (n - p). A parameter the data does not pin down (a singular J^T J) gets an infinite variance."""
    from statsmodels.stats.sandwich_covariance import S_hac_simple

    m, p = jacobian.shape
    r = np.asarray(residuals, dtype=float)
    scores = jacobian * r[:, None]
    inner = np.atleast_2d(S_hac_simple(scores, nlags=hac_lags(r))) * (m / max(m - p, 1))
    jtj = jacobian.T @ jacobian
    try:
        bread = np.linalg.inv(jtj)
        singular = np.zeros(p, dtype=bool)
    except np.linalg.LinAlgError:
        bread = np.linalg.pinv(jtj)
        singular = ~(np.diag(jtj) > 0)
    cov = bread @ inner @ bread.T
    cov[singular, singular] = np.inf
    return cov


def standard_errors(jacobian: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """Per-parameter standard errors from :func:`covariance`."""
    diag = np.diag(covariance(jacobian, residuals))
    return np.sqrt(np.where(diag >= 0, diag, np.inf))


def combined_stderr(jacobian: np.ndarray, residuals: np.ndarray, weights: np.ndarray) -> float:
    """Standard error of the combination ``weights @ x`` of the fitted parameters (e.g. log c1 = log c0 + log ratio)."""
    w = np.asarray(weights, dtype=float)
    return float(math.sqrt(max(float(w @ covariance(jacobian, residuals) @ w), 0.0)))


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan
