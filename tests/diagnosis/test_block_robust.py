"""The block-robust standard error against Monte Carlo truth on correlated noise."""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.fitting import FitResult, block_robust_stderr
from trunklab.datagen.diagnosis.loop import time_blocks


def _ols(t, y):
    J = np.column_stack([np.ones_like(t), t])
    x, *_ = np.linalg.lstsq(J, y, rcond=None)
    r = y - J @ x
    s2 = (r @ r) / (t.size - 2)
    return FitResult(("c", "slope"), x, r, J @ x, J, float(r @ r), 1, s2 * np.linalg.inv(J.T @ J))


def _ar1(rng, n, rho):
    e = rng.normal(size=n)
    out = np.empty(n)
    out[0] = e[0]
    for k in range(1, n):
        out[k] = rho * out[k - 1] + np.sqrt(1 - rho**2) * e[k]
    return out


def test_block_robust_error_tracks_the_true_spread_of_correlated_noise():
    rng = np.random.default_rng(0)
    n, units = 400, 4
    t = np.tile(np.linspace(0.0, 1.0, n), units)
    blocks = time_blocks([n] * units, per_unit=8)
    slopes, wald, robust = [], [], []
    for _ in range(300):
        noise = np.concatenate([_ar1(rng, n, 0.9) for _ in range(units)])
        fit = _ols(t, 2.0 * t + noise)
        slopes.append(fit.x[1])
        wald.append(fit.stderr[1])
        robust.append(block_robust_stderr(fit, blocks)[1])
    true_sd = np.std(slopes)
    assert np.median(wald) < 0.5 * true_sd  # white-noise formula: far too narrow
    assert 0.7 * true_sd < np.median(robust) < 1.3 * true_sd


def test_on_white_noise_it_agrees_with_wald():
    rng = np.random.default_rng(1)
    t = np.tile(np.linspace(0.0, 1.0, 500), 3)
    fit = _ols(t, 1.0 + 0.5 * t + rng.normal(size=t.size))
    robust = block_robust_stderr(fit, time_blocks([500] * 3))
    np.testing.assert_allclose(robust, fit.stderr, rtol=0.35)
