"""Levenberg-Marquardt for several least-squares problems in lockstep, one model call a step.

Refitting every candidate effect jointly with the baseline parameters is K independent
nonlinear fits of the same data. When the model's cost is one time loop whatever the number
of rows (the human modal Newmark), fitting them in lockstep costs little more than fitting
one: each iteration evaluates, for every unfinished problem, its trial point and the
forward-difference points around it in a single batched call (the Jacobian is computed
speculatively at the trial point, and reused if the point is accepted).

``predict_all(batches)`` takes a list of ``(k, X_k)`` (problem index, parameter rows) and
returns the list of predictions ``(len(X_k), n)``. Problems are :class:`FitProblem` whose
``predict`` is unused here.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from trunklab.datagen.diagnosis.fitting import FitProblem, FitResult, _result


def _points(problem: FitProblem, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    steps = problem.step.astype(float).copy()
    steps[x + steps > problem.upper] *= -1.0
    return np.vstack([x, x + np.diag(steps)]), steps


def fit_lockstep(problems: list[FitProblem], predict_all: Callable, max_iterations: int = 12,
                 rtol: float = 1e-5) -> list[FitResult]:
    K = len(problems)
    x = [np.clip(p.x0, p.lower, p.upper).astype(float) for p in problems]
    lam = [1e-3] * K
    done = [False] * K
    state = [None] * K  # (prediction, J, cost)
    n_eval = [0] * K

    def evaluate(indices, points):
        batches, steps = [], []
        for k in indices:
            pts, st = _points(problems[k], points[k])
            batches.append((k, pts))
            steps.append(st)
        outputs = predict_all(batches)
        results = {}
        for (k, pts), st, Y in zip(batches, steps, outputs):
            n_eval[k] += len(pts)
            y0 = Y[0]
            J = ((Y[1:] - y0[None, :]) / st[:, None]).T
            r = (problems[k].data - y0) / problems[k].sigma
            cost = float(r @ r) if np.all(np.isfinite(r)) else np.inf
            results[k] = (y0, np.where(np.isfinite(J), J, 0.0), cost)
        return results

    for k, res in evaluate(range(K), x).items():
        state[k] = res
    for _ in range(max_iterations):
        active = [k for k in range(K) if not done[k]]
        if not active:
            break
        trial = {}
        for k in active:
            p = problems[k]
            y0, J, cost = state[k]
            Jw = J / p.sigma
            r = (p.data - y0) / p.sigma
            A = Jw.T @ Jw
            g = Jw.T @ r
            damping = lam[k] * np.diag(np.diag(A)) + 1e-12 * np.trace(A) * np.eye(len(g))
            try:
                delta = np.linalg.solve(A + damping, g)
            except np.linalg.LinAlgError:
                delta = np.zeros_like(g)
            trial[k] = np.clip(x[k] + delta, p.lower, p.upper)
        results = evaluate(active, trial)
        for k in active:
            old_cost = state[k][2]
            new = results[k]
            moved = np.max(np.abs(trial[k] - x[k]) / np.maximum(np.abs(problems[k].step) * 1e3, 1e-300))
            if new[2] < old_cost:
                gain = (old_cost - new[2]) / max(old_cost, 1e-300)
                x[k], state[k] = trial[k], new
                # A small gain from a heavily damped (short, gradient-like) step is not
                # convergence: stop only when a near-Gauss-Newton step gains nothing.
                done[k] = (gain < rtol and lam[k] <= 1e-2) or moved < 1e-6
                lam[k] = max(lam[k] / 3.0, 1e-9)
            else:
                lam[k] *= 5.0
                done[k] = lam[k] > 1e6 or moved < 1e-9
    return [
        _result(problems[k], x[k], state[k][0], state[k][1], n_eval[k]) for k in range(K)
    ]
