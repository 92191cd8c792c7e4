"""The model-free core: least squares, Fisher intervals, the LM screen, the decision rule."""

from __future__ import annotations

import numpy as np
import pytest

from datagen.diagnosis.decide import decide
from datagen.diagnosis.fitting import FitProblem, aicc, fit
from datagen.diagnosis.metrics import linear_trend, noise_sd_from_differences, relative_rms
from datagen.diagnosis.screen import score_test


def decay_problem(data, t, sigma):
    # y = a exp(-t / tau): a nonlinear model with a textbook Fisher information.
    def predict(X):
        return X[:, :1] * np.exp(-t[None, :] / X[:, 1:2])

    return FitProblem(("amplitude", "time_constant"), np.array([1.0, 0.5]), np.array([0.0, 1e-3]),
                      np.array([10.0, 10.0]), np.array([1e-6, 1e-6]), predict, data, sigma)


def test_fit_recovers_parameters_and_intervals_cover():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 3, 300)
    truth = np.array([2.0, 0.8])
    covered, estimates = 0, []
    for _ in range(40):
        data = truth[0] * np.exp(-t / truth[1]) + rng.normal(0, 0.02, t.size)
        result = fit(decay_problem(data, t, 0.02))
        estimates.append(result.x)
        lo, hi = result.ci95("time_constant")
        covered += lo <= truth[1] <= hi
    estimates = np.array(estimates)
    np.testing.assert_allclose(estimates.mean(axis=0), truth, rtol=2e-3)
    # Wald intervals: the spread of the estimates matches the Fisher standard error.
    J = np.column_stack([np.exp(-t / truth[1]), truth[0] * t / truth[1] ** 2 * np.exp(-t / truth[1])])
    fisher_se = np.sqrt(np.diag(0.02**2 * np.linalg.inv(J.T @ J)))
    np.testing.assert_allclose(estimates.std(axis=0, ddof=1), fisher_se, rtol=0.35)
    assert covered >= 34  # 95 % nominal; binomial(40, 0.95) is below 34 with p ~ 1 %


def test_aicc_formula():
    assert aicc(2.0, 100, 3) == pytest.approx(100 * np.log(0.02) + 6 + 24 / 96)


def test_score_test_matches_closed_form_and_ignores_absorbable_columns():
    rng = np.random.default_rng(1)
    n = 2000
    x = np.linspace(-1, 1, n)
    baseline_J = np.column_stack([np.ones(n), x])
    residual = 0.3 * (x**2 - np.mean(x**2)) + rng.normal(0, 0.1, n)
    quadratic = score_test("q", residual, x**2, baseline_J, (0.0, np.inf))
    # The closed form: residual regressed on the part of x^2 orthogonal to (1, x).
    c = x**2 - np.mean(x**2)
    r2 = (c @ residual) ** 2 / ((c @ c) * (residual @ residual))
    assert quadratic.score == pytest.approx(n * r2)
    assert quadratic.strength_step == pytest.approx(0.3, rel=0.05)
    # A column the baseline already spans explains nothing new.
    assert score_test("lin", residual, 2 * x + 1, baseline_J, (0.0, np.inf)).score < 1e-9
    # A column that asks for a negative strength of a non-negative effect scores 0.
    assert score_test("neg", residual, -(x**2), baseline_J, (0.0, np.inf)).score == 0.0


def test_decision_requires_every_condition():
    n, sigma = 1000, 1e-3
    floor = n * sigma**2  # RSS of pure noise
    ok = dict(n_heldout=n, sigma=sigma, strength=0.3, ci95=(0.2, 0.4), allowed=(0, np.inf))
    accepted = decide(10 * floor, 1.1 * floor, **ok)
    assert accepted.accepted and accepted.excess_explained == pytest.approx(8.9 / 9)
    # Explains only a third of the excess over noise: not material.
    assert not decide(10 * floor, 7 * floor, **ok).accepted
    # Null data: all misfit is noise; a refit that trims noise is not a discovery.
    null = decide(1.0 * floor, 0.99 * floor, **ok)
    assert not null.accepted
    # ... and there is no share of an excess to report where there is no excess.
    assert null.excess_explained is None and null.heldout_chi2_drop == pytest.approx(10.0)
    assert not decide(10 * floor, 1.1 * floor, **{**ok, "ci95": (-0.1, 0.7)}).accepted
    assert not decide(10 * floor, 1.1 * floor, **{**ok, "strength": 0.0}).accepted


def test_an_excess_of_the_size_of_the_noise_need_not_be_halved():
    # 12 000 held-out values: a chi^2 of pure noise scatters by sqrt(2 n) = 155 about n.
    n, sigma = 12_000, 6e-3
    ok = dict(n_heldout=n, sigma=sigma, strength=0.24, ci95=(0.21, 0.27), allowed=(0, 1))
    chi2 = lambda value: value * sigma**2  # noqa: E731  (RSS from a chi^2)
    # The planted-gradient case: excess 160, drop 37, what is left (123) is within 2 sd (310).
    weak = decide(chi2(n + 160), chi2(n + 123), **ok)
    assert weak.accepted and weak.excess_explained < 0.5
    assert weak.heldout_chi2_left == pytest.approx(123)
    # The same drop leaving 500 beyond noise (more than 2 sd): not material.
    assert not decide(chi2(n + 537), chi2(n + 500), **ok).accepted
    # Within noise but a drop of 20 < 25: not significant.
    assert not decide(chi2(n + 160), chi2(n + 140), **ok).accepted


def test_noise_estimate_from_second_differences():
    rng = np.random.default_rng(2)
    t = np.arange(4000) / 2000.0
    signal = 0.02 * (1 - np.exp(-3 * t) * np.cos(2 * np.pi * 3 * t))
    noisy = signal + rng.normal(0, 5e-5, t.size)
    assert noise_sd_from_differences(noisy) == pytest.approx(5e-5, rel=0.05)
    assert relative_rms(noisy - signal, signal) == pytest.approx(
        5e-5 / np.sqrt(np.mean(signal**2)), rel=0.05)


def test_linear_trend_t_statistic():
    x = np.arange(10.0)
    assert linear_trend(x, 2 * x + 1)["slope"] == pytest.approx(2.0)
    rng = np.random.default_rng(3)
    assert abs(linear_trend(x, rng.normal(size=10))["t"]) < 4
