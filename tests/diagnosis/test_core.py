"""The model-free core: least squares, Fisher intervals, the LM screen, the decision rule."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.diagnosis.decide import decide
from trunklab.datagen.diagnosis.fitting import FitProblem, aicc, fit
from trunklab.datagen.diagnosis.metrics import linear_trend, noise_sd_from_differences, relative_rms
from trunklab.datagen.diagnosis.screen import score_test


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


# --- the diagnosis core both families share (core.py, outcome.py) ---------------------------

def _outcome(effect, accepted, delta_aicc):
    from trunklab.datagen.diagnosis.decide import Decision
    from trunklab.datagen.diagnosis.outcome import CandidateOutcome, HeldoutFigures

    decision = Decision(accepted, 0.1, None, 30.0 if accepted else 1.0, 5.0, () if accepted else ("no",))
    return CandidateOutcome(effect, 0.3, (0.2, 0.4), 12.0, 0.25, 0.01, 0.02, delta_aicc, decision,
                            HeldoutFigures(40.0, 9.0, 0.1), {"own_key": 1})


def test_ranking_puts_accepted_first_then_the_larger_aicc_gain():
    from trunklab.datagen.diagnosis.core import rank

    candidates = ("a", "b", "c", "d")
    outcomes = [_outcome("a", False, -500.0), _outcome("b", True, -20.0), _outcome("c", True, -90.0),
                _outcome("d", False, float("nan")), _outcome("plug", True, -1e6)]
    ranked = [o.effect for o in rank(outcomes, candidates)]
    # An unstable refit (non-finite dAICc) ranks last among the rejected; an effect the
    # user added that is no candidate follows every candidate, whatever its figures.
    assert ranked == ["c", "b", "a", "d", "plug"]


def test_the_missing_effect_is_the_first_accepted_candidate_and_add_overrides_with_effect():
    from trunklab.datagen.diagnosis.core import choose, rank

    candidates = ("a", "b")
    ranking = rank([_outcome("a", False, -500.0), _outcome("b", True, -20.0),
                    _outcome("plug", True, -900.0)], candidates)
    assert choose(ranking, candidates, None) == ("b", "b")
    assert choose(ranking, candidates, "a") == ("b", "a")
    rejected = rank([_outcome("a", False, -5.0), _outcome("b", False, -9.0)], candidates)
    assert choose(rejected, candidates, None) == (None, None)
    assert choose(rejected, candidates, "plug") == (None, "plug")


def test_report_keys_of_a_ranking_entry_and_of_with_effect():
    from trunklab.datagen.diagnosis.core import assemble_report
    from trunklab.datagen.diagnosis.decide import RULE
    from trunklab.datagen.diagnosis.outcome import WithEffect

    entry = _outcome("a", True, -20.0).to_json()
    assert set(entry) == {
        "effect", "score", "screen_score_nR2", "screen_strength", "strength", "ci95", "error",
        "heldout_error", "delta_aicc", "heldout_excess_explained", "heldout_chi2_drop",
        "heldout_chi2_left", "expected_heldout_chi2_drop", "expected_heldout_chi2_drop_sd",
        "detectable_strength", "accepted", "rejected_because", "own_key"}
    assert entry["ci95"] == [0.2, 0.4] and entry["score"] == 0.1 and entry["rejected_because"] == []
    w = WithEffect("a", 0.3, (0.2, 0.4), 0.01, 1.1, 2e-3, 0.02, 1.2, {"a": 0.3}, True, False, {},
                   {"aicc": -5.0}).to_json()
    assert set(w) == {"effect", "strength", "ci95", "error", "chi2_per_dof", "rss_m2", "heldout_error",
                      "heldout_chi2_per_dof", "parameters", "accepted", "added_by_user", "localise", "aicc"}
    report = assemble_report("human", {"error": 0.1}, [_outcome("a", True, -20.0)], "a", None,
                             {"baseline": []}, {"force_model": "f"})
    assert report["decision_rule"] is RULE and report["with_effect"] is None
    assert set(report) == {"model", "baseline", "ranking", "missing_effect", "with_effect",
                           "decision_rule", "force_model", "_curves"}


def test_delta_aicc_is_the_noise_known_form():
    from trunklab.datagen.diagnosis.core import delta_aicc

    sigma = 2e-3
    assert delta_aicc(90 * sigma**2, 100 * sigma**2, sigma) == pytest.approx(-8.0)
    assert delta_aicc(1.0, 1.0, 0.5, added_parameters=3) == pytest.approx(6.0)


def test_every_95_percent_interval_uses_one_z():
    from trunklab.datagen.diagnosis.core import CandidateFit
    from trunklab.datagen.diagnosis.decide import Z95, interval95
    from trunklab.datagen.diagnosis.elephant_fit import StrengthFit

    assert Z95 == 1.959964
    assert interval95(1.0, 0.5) == (1.0 - Z95 * 0.5, 1.0 + Z95 * 0.5)
    assert StrengthFit(1.0, 0.5, None).ci95 == interval95(1.0, 0.5)
    candidate = CandidateFit("a", 1.0, 0.5, (0.0, 2.0), 1.0, 1.0, 1.0, 1.0, 10, 0.1, 0.1, None)
    assert candidate.ci95 == interval95(1.0, 0.5)
    t = np.linspace(0, 3, 300)
    result = fit(decay_problem(2.0 * np.exp(-t / 0.8) + 0.01 * np.sin(40 * t), t, 0.01))
    i = result.names.index("time_constant")
    assert result.ci95("time_constant") == interval95(result.x[i], result.stderr[i])
