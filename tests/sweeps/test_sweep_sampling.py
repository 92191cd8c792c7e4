"""Samplers, marginals and the copula against independent properties.

References: the stratification of Latin hypercubes and of scrambled Sobol' (0, m, s)-nets,
scipy's own distributions (moments, medians), and the Gaussian-copula rank correlation
rho_S = (6/pi) asin(rho/2) (Kruskal 1958).
"""

import math

import numpy as np
import pytest
from scipy import stats

from trunklab.sweeps.correlation import correlation_matrix, couple
from trunklab.sweeps.distributions import Choice, LogNormal, Normal, TruncNormal, Uniform
from trunklab.sweeps.samplers import n_points, unit_samples


@pytest.mark.parametrize("sampler", ["sobol", "lhs", "random", "saltelli"])
def test_same_seed_same_points_other_seed_other_points(sampler):
    a = unit_samples(sampler, 16, 3, seed=5)
    b = unit_samples(sampler, 16, 3, seed=5)
    c = unit_samples(sampler, 16, 3, seed=6)
    assert a.shape == (n_points(sampler, 16, 3), 3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all((a >= 0) & (a <= 1))


@pytest.mark.parametrize("sampler", ["sobol", "lhs"])
def test_one_point_per_stratum_in_every_coordinate(sampler):
    # LHS by construction; scrambled Sobol' at n = 2^m because it is a (0, m, s)-net in base 2.
    n = 64
    u = unit_samples(sampler, n, 4, seed=11)
    for j in range(4):
        counts = np.bincount(np.floor(u[:, j] * n).astype(int), minlength=n)
        np.testing.assert_array_equal(counts, np.ones(n, dtype=int))


def test_marginals_match_scipy_moments():
    u = unit_samples("sobol", 4096, 1, seed=2)[:, 0]
    x = Normal(mean=175.0, std=7.0).ppf(u)
    assert x.mean() == pytest.approx(175.0, abs=0.05)
    assert x.std() == pytest.approx(7.0, rel=0.01)
    ln = LogNormal(median=1.0e6, sigma=0.3).ppf(u)
    assert np.median(ln) == pytest.approx(1.0e6, rel=0.01)
    assert ln.mean() == pytest.approx(stats.lognorm(0.3, scale=1.0e6).mean(), rel=0.01)
    tn = TruncNormal(mean=23.0, std=4.0, lo=18.0, hi=30.0)
    y = tn.ppf(u)
    assert y.min() >= 18.0 and y.max() <= 30.0
    ref = stats.truncnorm((18 - 23) / 4, (30 - 23) / 4, loc=23, scale=4)
    assert y.mean() == pytest.approx(ref.mean(), abs=0.02)
    un = Uniform(0.1, 0.4).ppf(u)
    assert un.mean() == pytest.approx(0.25, abs=1e-3)


def test_choice_frequencies_follow_weights():
    u = unit_samples("sobol", 1024, 1, seed=0)[:, 0]
    draws = Choice(values=(1.0, 2.0, 5.0), weights=(0.5, 0.25, 0.25)).ppf(u)
    freq = [np.mean(draws == v) for v in (1.0, 2.0, 5.0)]
    np.testing.assert_allclose(freq, [0.5, 0.25, 0.25], atol=0.01)


def test_unbounded_draws_stay_inside_their_declared_support():
    u = np.array([1e-15, 0.5, 1 - 1e-15])
    dist = Normal(mean=0.3, std=0.01)
    lo, hi = dist.support()
    x = dist.ppf(u)
    assert lo <= x.min() and x.max() <= hi


@pytest.mark.parametrize("rho", [-0.6, 0.3, 0.8])
def test_copula_rank_correlation_matches_closed_form(rho):
    u = unit_samples("random", 20000, 2, seed=1)
    v = couple(u, correlation_matrix(["a", "b"], [("a", "b", rho)]))
    height = Normal(175.0, 7.0).ppf(v[:, 0])
    bmi = LogNormal(23.0, 0.15).ppf(v[:, 1])
    spearman = stats.spearmanr(height, bmi).statistic
    assert spearman == pytest.approx(6 / math.pi * math.asin(rho / 2), abs=0.015)
    # The copula couples ranks only: each marginal is still uniform.
    for j in range(2):
        assert stats.kstest(v[:, j], "uniform").pvalue > 1e-3
