"""CanonicalClarabel: re-solving a DPP problem from its canonical data gives what
problem.solve gives (primal, duals, status, value), with Parameters in A, b and q."""

import cvxpy as cp
import numpy as np
import pytest

from trunklab.datagen.elephant.canonical_solve import CanonicalClarabel


def _problem():
    x = cp.Variable(5)
    A, b, g = cp.Parameter((8, 5)), cp.Parameter(8), cp.Parameter(5)
    constraints = [cp.sum(x) == 1, x >= 0, x <= 0.6]
    problem = cp.Problem(cp.Minimize(cp.sum_squares(A @ x - b) + g @ x), constraints)
    return problem, x, (A, b, g), constraints


def test_matches_problem_solve_over_parameter_draws():
    problem, x, (A, b, g), constraints = _problem()
    fast = CanonicalClarabel(problem)
    rng = np.random.default_rng(4)
    n_active = 0
    for draw in range(6):
        values = {A: rng.normal(size=(8, 5)), b: 3 * rng.normal(size=8), g: rng.normal(size=5)}
        status, primal, duals = fast.solve(values, (x,), constraints)
        if draw == 0:  # first solve goes through cvxpy's inversion: the problem's value is set
            value_fast = problem.value
        for param, value in values.items():
            param.value = value
        problem.solve(solver="CLARABEL")
        assert status == problem.status == "optimal"
        if draw == 0:
            assert value_fast == pytest.approx(problem.value, rel=1e-9)
        assert np.allclose(primal[x], x.value, rtol=1e-9, atol=1e-10)
        for con in constraints:
            assert np.allclose(duals[con], con.dual_value, rtol=1e-9, atol=1e-10)
        n_active += int(np.sum(duals[constraints[1]] > 1e-6) + np.sum(duals[constraints[2]] > 1e-6))
    assert n_active > 0  # the draws exercise the bounds, not only the equality


def test_refuses_parameters_with_attributes():
    x = cp.Variable(3)
    a = cp.Parameter(3, nonneg=True)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(x - a)), [x >= 0])
    with pytest.raises(ValueError, match="attributes"):
        CanonicalClarabel(problem).solve({a: np.ones(3)}, (x,))


def test_rejects_wrong_shape():
    problem, x, (A, b, g), _ = _problem()
    with pytest.raises(ValueError, match="shape"):
        CanonicalClarabel(problem).solve({A: np.ones((5, 8)), b: np.ones(8), g: np.ones(5)}, (x,))
