"""Weighted nonlinear least squares over batched forward models, with Fisher intervals.

A :class:`FitProblem` is a forward model ``predict(X) -> Y`` that maps a batch of parameter
vectors ``X (B, p)`` to predictions ``Y (B, n)`` of one data vector ``data (n,)`` with noise
scale ``sigma``. Batching matters: the finite-difference Jacobian of ``p`` parameters costs
one batched model call instead of ``p`` serial ones.

``fit(problem)`` runs a bounded trust-region least-squares fit (scipy ``least_squares``)
and returns a :class:`FitResult` with the RSS, AICc, the Gauss-Newton covariance
``s^2 (J^T J)^-1`` (``s^2 = RSS / (n - p)``, which absorbs any misfit into the noise scale)
and 95 % Wald intervals.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import least_squares

from trunklab.datagen.diagnosis.decide import interval95


@dataclass(frozen=True, eq=False)
class FitProblem:
    names: tuple[str, ...]
    x0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    step: np.ndarray  # forward finite-difference step of each parameter
    predict: Callable[[np.ndarray], np.ndarray]  # (B, p) -> (B, n)
    data: np.ndarray  # (n,)
    sigma: float = 1.0


@dataclass(frozen=True, eq=False)
class FitResult:
    names: tuple[str, ...]
    x: np.ndarray
    residual: np.ndarray  # data - prediction, (n,)
    prediction: np.ndarray
    jacobian: np.ndarray  # d prediction / d x at x, (n, p)
    rss: float
    n_evaluations: int
    covariance: np.ndarray = field(repr=False)

    @property
    def n(self) -> int:
        return int(self.residual.size)

    @property
    def k(self) -> int:
        return int(self.x.size)

    @property
    def aicc(self) -> float:
        return aicc(self.rss, self.n, self.k)

    @property
    def stderr(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, np.inf))

    def ci95(self, name: str) -> tuple[float, float]:
        i = self.names.index(name)
        return interval95(self.x[i], self.stderr[i])

    def value(self, name: str) -> float:
        return float(self.x[self.names.index(name)])


def block_robust_stderr(result: "FitResult", blocks: list[slice]) -> np.ndarray:
    """Standard errors that stay honest when the noise is correlated within blocks.

    The cluster sandwich (J^T J)^-1 [sum_b (J_b^T r_b)(J_b^T r_b)^T] (J^T J)^-1 with the
    small-sample factor G/(G-1) (n-1)/(n-p), G blocks. Why: noise that enters through the
    model's input (the load cell's, carried through the trunk's dynamics into the
    displacement) is correlated over the trunk's response time, so the white-noise
    covariance s^2 (J^T J)^-1 is too narrow; blocks longer than that correlation time are
    nearly independent.
    """
    J, r = result.jacobian, result.residual
    n, p = J.shape
    g = len(blocks)
    if g < 2 or n <= p:
        return np.full(p, np.inf)
    bread = np.linalg.pinv(J.T @ J)
    scores = np.array([J[b].T @ r[b] for b in blocks])
    meat = scores.T @ scores
    cov = (g / (g - 1)) * ((n - 1) / (n - p)) * bread @ meat @ bread
    return np.sqrt(np.clip(np.diag(cov), 0.0, np.inf))


def aicc(rss: float, n: int, k: int) -> float:
    """Corrected Akaike criterion n ln(RSS/n) + 2k + 2k(k+1)/(n-k-1)."""
    return float(n * np.log(rss / n) + 2 * k + 2 * k * (k + 1) / max(n - k - 1, 1))


def jacobian_fd(problem: FitProblem, x: np.ndarray, y0: np.ndarray) -> np.ndarray:
    """Forward differences, stepping inward from an upper bound; one batched model call."""
    p = x.size
    steps = problem.step.astype(float).copy()
    flip = x + steps > problem.upper
    steps[flip] *= -1.0
    batch = np.repeat(x[None, :], p, axis=0) + np.diag(steps)
    y = problem.predict(batch)
    return ((y - y0[None, :]) / steps[:, None]).T


def fit(problem: FitProblem, max_nfev: int = 30, xtol: float = 1e-6) -> FitResult:
    """Least-squares estimate of the parameters of ``problem``."""
    cache: dict[bytes, np.ndarray] = {}
    count = [0]

    def predict_one(x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.predict(np.asarray(x, float)[None, :])[0]
            count[0] += 1
        return cache[key]

    # A trial step into a region where the model blows up (a softening spring past its
    # turning point, say) must read as a bad step, not stop the fit: non-finite predictions
    # get a residual far worse than predicting zero everywhere.
    penalty = 10.0 * (np.abs(problem.data).max() + problem.sigma) / problem.sigma

    def residual(x):
        r = (predict_one(x) - problem.data) / problem.sigma
        return np.where(np.isfinite(r), r, penalty)

    def jac(x):
        count[0] += x.size
        J = jacobian_fd(problem, np.asarray(x, float), predict_one(x)) / problem.sigma
        return np.where(np.isfinite(J), J, 0.0)

    x0 = np.clip(problem.x0, problem.lower, problem.upper)
    solution = least_squares(
        residual, x0, jac=jac, bounds=(problem.lower, problem.upper),
        x_scale=np.abs(problem.step) * 10, max_nfev=max_nfev, xtol=xtol, ftol=1e-10,
        method="trf",
    )
    x = solution.x
    prediction = predict_one(x)
    J = jacobian_fd(problem, x, prediction)
    count[0] += x.size
    return _result(problem, x, prediction, J, count[0])


def evaluate(problem: FitProblem, x: np.ndarray, jacobian: bool = False) -> FitResult:
    """The residuals (and optionally Jacobian) at ``x`` without fitting."""
    prediction = problem.predict(np.asarray(x, float)[None, :])[0]
    J = jacobian_fd(problem, x, prediction) if jacobian else np.zeros((prediction.size, x.size))
    return _result(problem, np.asarray(x, float), prediction, J, 1 + jacobian * x.size)


def _result(problem, x, prediction, J, n_eval) -> FitResult:
    r = problem.data - prediction
    rss = float(r @ r)
    n, p = J.shape
    s2 = rss / max(n - p, 1)
    try:
        cov = s2 * np.linalg.pinv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.full((p, p), np.inf)
    return FitResult(problem.names, x, r, prediction, J, rss, n_eval, cov)
