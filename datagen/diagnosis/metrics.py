"""Error measures shared by every model: relative RMS, chi^2/dof and a noise estimate.

``relative_rms(residual, data) = ||residual|| / ||data||`` is the headline error of
docs/diagnosis.md (T8 displacement for the human, backbone positions for the elephant).
``noise_sd_from_differences`` estimates white measurement noise from the data alone: for a
signal sampled much faster than it changes, the second difference removes the signal and
leaves ``e[k+1] - 2 e[k] + e[k-1]`` with variance ``6 sigma^2``; the median absolute
deviation makes the estimate robust to the few samples where the signal does change fast
(the force onset).
"""

from __future__ import annotations

import numpy as np


def relative_rms(residual: np.ndarray, data: np.ndarray) -> float:
    return float(np.linalg.norm(residual) / max(np.linalg.norm(data), 1e-300))


def noise_sd_from_differences(signal: np.ndarray, axis: int = -1) -> float:
    second = np.diff(signal, n=2, axis=axis).ravel()
    mad = np.median(np.abs(second - np.median(second)))
    return float(1.482602 * mad / np.sqrt(6.0))


def chi2_per_dof(residual: np.ndarray, sigma: float, n_parameters: int) -> float:
    dof = max(residual.size - n_parameters, 1)
    return float(np.sum((residual / sigma) ** 2) / dof)


def linear_trend(x: np.ndarray, y: np.ndarray) -> dict:
    """Least-squares slope of y on x with its t statistic (a trend is significant at |t| > 3)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size < 3 or np.ptp(x) == 0:
        return {"slope": 0.0, "t": 0.0, "n": int(x.size)}
    A = np.column_stack([np.ones_like(x), x - x.mean()])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    s2 = float(resid @ resid) / max(x.size - 2, 1)
    se = np.sqrt(s2 / float(((x - x.mean()) ** 2).sum())) if s2 > 0 else 0.0
    t = float(coef[1] / se) if se > 0 else float(np.sign(coef[1]) * np.inf) if coef[1] else 0.0
    return {"slope": float(coef[1]), "t": t, "n": int(x.size)}


def bound_side(value: float, lower: float, upper: float, rel_tol: float = 1e-4) -> str | None:
    """"lower" or "upper" where ``value`` sits within ``rel_tol`` of the range's width at
    that bound, else None: a fit that ended there was stopped by its range, not the data."""
    tol = rel_tol * (upper - lower)
    return "lower" if value <= lower + tol else "upper" if value >= upper - tol else None
