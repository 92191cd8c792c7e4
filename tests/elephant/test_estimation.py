"""Force estimation: clean-data recovery of the per-segment forces within 2 %, error growing
with noise, a DPP problem, failed steps flagged, and the fast canonical-data path equal to
cvxpy's problem.solve and to scipy's bounded least squares where bounds are active."""

import numpy as np
import pytest

from trunklab.datagen.elephant import ElephantTrunk, generate_reaching_trials
from trunklab.datagen.elephant.estimation import StepProblem, estimate_forces


@pytest.fixture(scope="module")
def trial():
    trunk = ElephantTrunk()
    _, truth = generate_reaching_trials(2, seed=11, trunk=trunk, duration_range_s=(1.0, 1.2))
    return trunk, truth


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_problem_is_dpp(trial):
    assert StepProblem(trial[0]).problem.is_dcp(dpp=True)


def test_clean_recovery_within_two_percent(trial):
    trunk, truth = trial
    for k in range(2):
        est = estimate_forces(trunk, truth.t_s[k], truth.positions_m[k])
        assert not est.failed.any()
        true = truth.segment_forces_N[k]
        for v in range(3):  # dF_L, F_mL, F_R separately
            assert _rel(est.segment_forces_N[..., v], true[..., v]) < 0.02
        assert np.median(est.residual_rel) < 1e-2


def test_error_grows_with_noise(trial):
    trunk, truth = trial
    rng = np.random.default_rng(0)
    errors = []
    for noise in (0.0, 2e-4, 1e-3):
        pos = truth.positions_m[1] + rng.normal(0, noise, truth.positions_m[1].shape)
        est = estimate_forces(trunk, truth.t_s[1], pos)
        errors.append(_rel(est.segment_forces_N, truth.segment_forces_N[1]))
    assert errors[0] < errors[1] < errors[2]


def test_infeasible_step_is_flagged(trial):
    trunk, truth = trial
    pos = truth.positions_m[0][:15].copy()
    # Pushing the tip sections apart needs compressive muscles: residual must show it.
    pos[:, -10:, 2] -= np.linspace(0, 0.5, 15)[:, None]
    est = estimate_forces(trunk, truth.t_s[0][:15], pos)
    assert est.residual_rel.max() > 0.05 or est.failed.any()
    assert len(est.status) == 15


def _pushed_step(trunk, truth, k, push):
    """(R, c) of a real step whose target needs compressive dorsal/ventral/radial forces,
    so that bounds are active at the constrained optimum."""
    from trunklab.datagen.elephant.estimation import differentiate, step_system

    x, v, a = differentiate(truth.t_s[0], truth.positions_m[0])
    G, r = step_system(trunk, x[k], v[k], a[k])
    f_ref = trunk.total_mass_kg * trunk.gravity_m_s2
    q, R = np.linalg.qr(G / f_ref)
    f_true = truth.segment_forces_N[0][k].ravel()
    f_bad = f_true.copy()
    f_bad[2::3] -= push * np.abs(f_true[2::3]).max()  # radial tensions pushed below zero
    f_bad[0::3] += 3.0 * push * np.abs(f_true[1::3]).max()  # dF_L beyond what F_mL allows
    return R, R @ f_bad  # G f / F0 = Q R f, so c = Q^T r / F0 = R f


def _bounded_least_squares(trunk, R, c, f_prev, lam):
    """The same step objective solved by scipy's bounded-variable least squares (BVLS) in
    the dorsal, ventral and radial tensions, where the bounds are boxes."""
    from scipy.optimize import lsq_linear

    from trunklab.datagen.elephant.estimation import TIKHONOV_WEIGHT, force_bounds_N

    long_max, rad_max = force_bounds_N(trunk)
    hi = np.stack([long_max, long_max, rad_max], -1).ravel()
    w = 1.0 / hi
    n = hi.size
    T = np.zeros((n, n))  # (dF_L, F_mL, F_R) = T (dorsal, ventral, radial)
    for s in range(n // 3):
        T[3 * s, 3 * s], T[3 * s, 3 * s + 1] = 1.0, -1.0
        T[3 * s + 1, 3 * s], T[3 * s + 1, 3 * s + 1] = 0.5, 0.5
        T[3 * s + 2, 3 * s + 2] = 1.0
    A = np.vstack([R @ T, np.sqrt(TIKHONOV_WEIGHT) * w[:, None] * T, np.sqrt(lam) * w[:, None] * T])
    b = np.concatenate([c, np.zeros(n), np.sqrt(lam) * w * f_prev])
    sol = lsq_linear(A, b, bounds=(np.zeros(n), hi), method="bvls", tol=1e-14)
    return T @ sol.x


def test_fast_path_equals_problem_solve_and_bvls_with_active_bounds(trial):
    trunk, truth = trial
    fast, reference = StepProblem(trunk), StepProblem(trunk, fast=False)
    assert fast.fast and not reference.fast
    f_prev = np.zeros(fast.n)
    for k, push in ((20, 0.5), (40, 1.0), (60, 2.0)):
        R, c = _pushed_step(trunk, truth, k, push)
        f_fast, status_fast, active_fast = fast.solve(R, c, f_prev, 1e-4)
        f_ref, status_ref, active_ref = reference.solve(R, c, f_prev, 1e-4)
        assert status_fast == status_ref == "optimal"
        assert active_fast == active_ref and active_fast > 0
        assert _rel(f_fast, f_ref) < 1e-9  # same canonical data, same solver and settings
        # Independent solver and formulation (tensions in boxes, exact active set): the
        # interior point stops at Clarabel's default 1e-8 gap tolerances, about 1e-6 here.
        assert _rel(f_fast, _bounded_least_squares(trunk, R, c, f_prev, 1e-4)) < 1e-5
        f_prev = f_fast


def test_estimate_forces_same_on_fast_and_cvxpy_paths(trial):
    trunk, truth = trial
    pos = truth.positions_m[0][:15].copy()
    pos[:, -10:, 2] -= np.linspace(0, 0.5, 15)[:, None]  # tip pushed apart: bounds active
    fast = estimate_forces(trunk, truth.t_s[0][:15], pos)
    reference = estimate_forces(trunk, truth.t_s[0][:15], pos, problem=StepProblem(trunk, fast=False))
    assert fast.status == reference.status
    assert np.array_equal(fast.n_active_bounds, reference.n_active_bounds)
    assert fast.n_active_bounds.max() > 0
    assert _rel(fast.segment_forces_N, reference.segment_forces_N) < 1e-9
