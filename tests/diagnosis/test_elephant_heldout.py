"""The held-out rotation of the elephant diagnosis: every trial is judged exactly once, and
never by a strength that was fitted on it."""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis import elephant_heldout
from trunklab.datagen.diagnosis.elephant_fit import EffectProblem, fit_programmes
from trunklab.datagen.diagnosis.elephant_heldout import crossvalidate, grid_starts, other_folds
from trunklab.datagen.diagnosis.elephant_loop import measured_trials, split, trunk_with
from trunklab.datagen.measurements.elephant_backbone import load_elephant_backbone
from trunklab.datagen.measurements.synthesize import synthesize


def test_the_folds_hold_out_every_trial_exactly_once():
    for n in range(3, 13):
        trials = list(range(n))
        fit_k, held_k = split(trials)
        folds = [held_k] + other_folds(fit_k)
        assert sorted(k for fold in folds for k in fold) == trials, n
        assert all(fold for fold in folds)


def test_a_fold_strength_is_never_fitted_on_the_trials_it_judges(tmp_path, monkeypatch):
    path = synthesize("elephant", "stiffness_gradient=0.4", "1", 11, tmp_path / "m.parquet",
                      n_trials=4, duration_range_s=(0.2, 0.25))
    trials = measured_trials(load_elephant_backbone(path))
    fit_k, held_k = split(trials)
    base_trunk = trunk_with(None, 0.0)
    base = fit_programmes(trials, [base_trunk] * 4, grid_starts(trials, base_trunk)[0], max_iter=2)
    fitted_on = []
    real = elephant_heldout.fit_strengths

    def recording(fold_trials, *args, **kwargs):
        fitted_on.extend({t.name for t in trial_list} for trial_list in fold_trials)
        return real(fold_trials, *args, **kwargs)

    monkeypatch.setattr(elephant_heldout, "fit_strengths", recording)
    problem = EffectProblem(lambda th: trunk_with("stiffness_gradient", th), 0.01, (0.0, 0.95))
    folds = other_folds(fit_k)
    out = crossvalidate(trials, folds, problem, 0.4, base.numbers, base, base_trunk, 3e-3)
    assert [f.held_k for f in out] == [tuple(f) for f in folds]
    for fold, names in zip(out, fitted_on):
        judged = {trials[k].name for k in fold.held_k}
        assert not judged & names
        assert names | judged == {t.name for t in trials}
        assert 0.0 < fold.strength < 0.95
        # the candidate's held-out programmes are fitted under its own strength, the
        # baseline's alongside: two fits of the same trials
        assert len(fold.base.residual) == len(fold.candidate.residual) == len(fold.held_k)
        assert np.all(np.isfinite(fold.candidate.rss))
