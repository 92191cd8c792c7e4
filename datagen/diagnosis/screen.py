"""Score (Lagrange-multiplier) screen of candidate effects at strength 0.

For an omitted parameter theta the LM statistic is n R^2 of the baseline residual regressed
on the effect's sensitivity column dy/dtheta at theta = 0, after that column has been made
orthogonal to the baseline parameters' columns (the part of the effect a refit of the
baseline could already absorb is not evidence for the effect). Under the null it is
chi^2(1); we report it with its one-sided sign: an effect whose allowed strengths are
non-negative cannot explain a residual that asks for a negative strength, so such a
candidate scores 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


# Below this fraction the orthogonalised column is round-off, not a direction.
MIN_ORTHOGONAL_FRACTION = 1e-6


@dataclass(frozen=True)
class ScreenScore:
    effect: str
    score: float  # n R^2, one-sided
    r_squared: float
    strength_step: float  # the one-step (Gauss-Newton) estimate of theta from the screen
    orthogonal_fraction: float  # |column after orthogonalisation| / |column|


def score_test(
    effect: str,
    residual: np.ndarray,
    sensitivity: np.ndarray,
    baseline_jacobian: np.ndarray,
    allowed: tuple[float, float],
) -> ScreenScore:
    """LM score of one candidate; all arrays noise-weighted alike."""
    q, _ = np.linalg.qr(baseline_jacobian)
    column = sensitivity - q @ (q.T @ sensitivity)
    norm_full = float(np.linalg.norm(sensitivity))
    norm = float(np.linalg.norm(column))
    if norm_full == 0.0 or not np.isfinite(norm) or norm < MIN_ORTHOGONAL_FRACTION * norm_full:
        # The baseline parameters can absorb the whole column: theta is not identifiable.
        return ScreenScore(effect, 0.0, 0.0, 0.0, norm / norm_full if norm_full else 0.0)
    coefficient = float(column @ residual) / norm**2
    r_squared = float((column @ residual) ** 2 / (norm**2 * float(residual @ residual)))
    lo, hi = allowed
    physical = (coefficient > 0 and hi > 0) or (coefficient < 0 and lo < 0)
    score = residual.size * r_squared if physical else 0.0
    return ScreenScore(effect, float(score), r_squared, coefficient, norm / norm_full)
