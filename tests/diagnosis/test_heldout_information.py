"""The expected held-out chi^2 drop against Monte Carlo on a linear-Gaussian model.

Eight "trials" share one strength and each has its own three nuisance parameters (the
force programmes of the elephant loop, the baseline parameters of the human one). Trial k
is in fold k mod 4; the fitting set is every trial outside fold 0, as in the elephant loop.
Each fold is judged at a strength fitted on the other seven trials, with the nuisance
refitted on the fold at that strength and at zero; the drops are summed over folds. The
closed form of :func:`heldout_information` must give the mean and spread of that sum, and
at its detectable strength the rule's threshold must be passed about half the time.
"""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.diagnosis.decide import MIN_HELDOUT_CHI2_DROP, heldout_information

N_TRIALS, N_VALUES, N_FOLDS, REPLICATES = 8, 60, 4, 4000


def _design(rng):
    """One design for every trial: nuisance columns A (n, 3) and the strength's column g,
    returned as g with A projected out (what the strength alone can explain)."""
    t = np.linspace(0.0, 1.0, N_VALUES)
    A = np.column_stack([np.ones_like(t), t, np.sin(3 * t)])
    g = np.exp(-((t - 0.6) / 0.2) ** 2) + 0.3 * rng.standard_normal(N_VALUES)
    q, _ = np.linalg.qr(A)
    return g - q @ (q.T @ g)


def _pooled_drops(strength, g_perp, rng):
    """Summed held-out chi^2 drops over the folds, one per replicate (noise sd 1)."""
    y = strength * g_perp + rng.standard_normal((REPLICATES, N_TRIALS, N_VALUES))
    # Only the part of y outside the nuisance columns matters, and g_perp . y sees only it.
    score = y @ g_perp  # (replicates, trials)
    info = g_perp @ g_perp
    folds = np.arange(N_TRIALS) % N_FOLDS
    total = np.zeros(REPLICATES)
    for f in range(N_FOLDS):
        held = folds == f
        s_hat = score[:, ~held].sum(axis=1) / (info * np.count_nonzero(~held))
        total += np.sum(2.0 * s_hat[:, None] * score[:, held] - s_hat[:, None] ** 2 * info, axis=1)
    return total


@pytest.mark.parametrize("z", [2.0, 4.0, 8.0])
def test_expected_drop_matches_monte_carlo(z):
    rng = np.random.default_rng(int(10 * z))
    g_perp = _design(rng)
    n_fit_trials = N_TRIALS - N_TRIALS // N_FOLDS
    sd_fit = 1.0 / np.sqrt(n_fit_trials * (g_perp @ g_perp))
    strength = z * sd_fit
    drops = _pooled_drops(strength, g_perp, rng)
    info = heldout_information(strength, sd_fit, n_fit_trials * N_VALUES,
                               [N_TRIALS // N_FOLDS * N_VALUES] * N_FOLDS, N_TRIALS * N_VALUES)
    mc_error = drops.std() / np.sqrt(REPLICATES)
    assert info.expected_chi2_drop == pytest.approx(drops.mean(), abs=4 * mc_error)
    # The spread is the leading term only (it leaves out the fitted strength's own spread),
    # so it is low where the effect is weak: by 9 % at s/sd = 2.
    assert info.expected_chi2_drop_sd == pytest.approx(drops.std(), rel=0.05 if z >= 4 else 0.15)


def test_at_the_detectable_strength_the_threshold_is_passed_about_half_the_time():
    rng = np.random.default_rng(7)
    g_perp = _design(rng)
    n_fit_trials = N_TRIALS - N_TRIALS // N_FOLDS
    sd_fit = 1.0 / np.sqrt(n_fit_trials * (g_perp @ g_perp))
    folds = [N_TRIALS // N_FOLDS * N_VALUES] * N_FOLDS
    limit = heldout_information(0.0, sd_fit, n_fit_trials * N_VALUES, folds,
                                N_TRIALS * N_VALUES).detectable_strength
    passed = np.mean(_pooled_drops(limit, g_perp, rng) >= MIN_HELDOUT_CHI2_DROP)
    assert 0.4 < passed < 0.6
    # A third of it is almost never reported, three times it almost always.
    assert np.mean(_pooled_drops(limit / 3, g_perp, rng) >= MIN_HELDOUT_CHI2_DROP) < 0.01
    assert np.mean(_pooled_drops(3 * limit, g_perp, rng) >= MIN_HELDOUT_CHI2_DROP) > 0.99


def test_a_single_split_and_a_degenerate_fit():
    # One held-out fold of a quarter of the values: its information is a third of the fit's.
    info = heldout_information(0.3, 0.1, 300, [100], 400)
    assert info.expected_chi2_drop == pytest.approx(9.0 / 3.0 - 1.0 / 3.0)
    assert info.detectable_strength == pytest.approx(0.1 * np.sqrt((25 + 1 / 3) * 3))
    assert heldout_information(0.3, 0.0, 300, [100], 400) is None
    assert heldout_information(0.3, float("nan"), 300, [100], 400) is None
