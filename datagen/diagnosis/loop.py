"""The diagnosis loop over any :class:`~datagen.diagnosis.adapter.DiagnosisModel`.

1. Calibrate the baseline on the fitting units; compare on those and on held-out units
   (relative RMS, chi^2/dof with the noise estimated from the data) and localise the misfit.
2. Screen every candidate effect with the LM score of its orthogonalised sensitivity column.
3. Refit every candidate jointly with the baseline parameters (warm-started from the
   screen's one-step estimate); RSS and AICc before and after; Wald 95 % interval.
4. Decide on held-out units (:mod:`datagen.diagnosis.decide`). The best accepted candidate,
   or the ``add`` effect when given, is the reported ``with_effect``. Each ranking entry
   also says what the held-out levels could show of its effect
   (:func:`datagen.diagnosis.decide.heldout_information`: the expected held-out chi^2 drop
   and the detectable strength).

Returns a plain dict shaped like DESIGN.md's report.json plus the arrays the report
writer plots (under the key ``"_curves"``, which the writer strips).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from datagen.diagnosis.adapter import DiagnosisModel
from datagen.diagnosis.decide import RULE, decide, heldout_information
from datagen.diagnosis.fitting import FitProblem, block_robust_stderr, evaluate, fit
from datagen.diagnosis.lockstep import fit_lockstep
from datagen.diagnosis.metrics import chi2_per_dof, relative_rms
from datagen.diagnosis.screen import score_test
from datagen.diagnosis.threads import single_thread_blas
from datagen.effects import make_effect


# Strengths tried (in units of the effect's typical strength) to start each refit.
SCAN_MULTIPLES = np.array([0.25, 0.5, 1.0, 2.0, 4.0, 8.0])


@dataclass(frozen=True)
class _Held:
    residual: np.ndarray
    prediction: np.ndarray


def _problem(adapter: DiagnosisModel, units, effect: str | None, x0=None) -> FitProblem:
    p = len(adapter.base_names)
    if effect is None:
        predict = lambda X: adapter.predict(units, X, None, np.zeros(len(X)))  # noqa: E731
        return FitProblem(
            adapter.base_names, adapter.base_x0 if x0 is None else x0, adapter.base_lower,
            adapter.base_upper, adapter.base_step, predict, adapter.data(units), adapter.sigma,
        )
    cls = type(make_effect(effect, 0.0))
    lo, hi = cls.allowed
    predict = lambda X: adapter.predict(units, X[:, :p], effect, X[:, p])  # noqa: E731
    return FitProblem(
        adapter.base_names + (effect,),
        x0,
        np.append(adapter.base_lower, lo),
        np.append(adapter.base_upper, min(hi, 1e6)),
        np.append(adapter.base_step, 0.05 * cls.typical),
        predict, adapter.data(units), adapter.sigma,
    )


BLOCKS_PER_UNIT = 8  # each fitted record cut into eighths for the block-robust interval


def time_blocks(unit_sizes: list[int], per_unit: int = BLOCKS_PER_UNIT) -> list[slice]:
    """Contiguous blocks of the concatenated residual: each unit cut into equal parts."""
    blocks, start = [], 0
    for size in unit_sizes:
        edges = np.linspace(start, start + size, per_unit + 1).astype(int)
        blocks += [slice(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]
        start += size
    return blocks


def robust_stderr(result, name: str, blocks: list[slice]) -> float:
    """The larger of the white-noise (Wald) and the block-robust standard errors; the
    strength's 95 % interval is its value +- 1.959964 times this."""
    i = result.names.index(name)
    return float(max(result.stderr[i], block_robust_stderr(result, blocks)[i]))


def _errors(adapter, result, units) -> dict:
    data = adapter.data(units)
    return {
        "error": relative_rms(result.residual, data),
        "chi2_per_dof": chi2_per_dof(result.residual, adapter.sigma, result.k),
        "rss_m2": result.rss,
        "aicc": result.aicc,
    }


def run_loop(adapter: DiagnosisModel, add: str | None = None, progress: bool = True) -> dict:
    with single_thread_blas():
        return _run_loop(adapter, add, progress)


def _run_loop(adapter: DiagnosisModel, add: str | None, progress: bool) -> dict:
    fit_units, held_units = adapter.split()
    steps = tqdm(total=2 + 2 * len(adapter.candidates) + (add is not None), desc=f"diagnose {adapter.model}",
                 disable=not progress, leave=False)
    base = fit(_problem(adapter, fit_units, None))
    base_held = evaluate(_problem(adapter, held_units, None), base.x)
    steps.update(1)
    baseline = {
        **_errors(adapter, base, fit_units),
        "heldout_error": relative_rms(base_held.residual, adapter.data(held_units)),
        "heldout_chi2_per_dof": chi2_per_dof(base_held.residual, adapter.sigma, 0),
        "parameters": dict(zip(adapter.base_names, map(float, base.x))),
        "ci95": {n: list(base.ci95(n)) for n in adapter.base_names},
        "noise_sd": adapter.sigma,
        "input_preprocessing": getattr(adapter, "input_preprocessing", None),
        "fit_units": [adapter.unit_labels[i] for i in fit_units],
        "heldout_units": [adapter.unit_labels[i] for i in held_units],
        "localise": adapter.localise(fit_units, base.residual),
        "localise_heldout": adapter.localise(held_units, base_held.residual),
    }
    steps.update(1)

    # Screen: sensitivity columns at strength 0, all candidates in one batched call.
    classes = {name: type(make_effect(name, 0.0)) for name in adapter.candidates}
    if add is not None:
        classes.setdefault(add, type(make_effect(add, 0.0)))
    fd = {name: 0.05 * cls.typical for name, cls in classes.items()}
    shifted = adapter.predict_many(fit_units, [(name, base.x[None, :], np.array([fd[name]]))
                                               for name in adapter.candidates])
    screens = {}
    for name, y_h in zip(adapter.candidates, shifted):
        column = (y_h[0] - base.prediction) / fd[name]
        screens[name] = score_test(name, base.residual / adapter.sigma, column / adapter.sigma,
                                   base.jacobian / adapter.sigma, classes[name].allowed)
    steps.update(len(adapter.candidates))

    # Refit every candidate (and the --add effect) jointly with the baseline, in lockstep,
    # each started at the best strength of a coarse scan (baseline fixed): the one-step
    # screen estimate is linear in theta and underestimates saturating effects (friction).
    names = list(classes)
    scans = []
    for name in names:
        lo, hi = classes[name].allowed
        typical = classes[name].typical
        start = screens[name].strength_step if name in screens else typical
        scans.append(np.unique(np.clip(np.append(typical * SCAN_MULTIPLES, start),
                                       lo + 1e-3 * typical, min(hi, 1e6))))
    scanned = adapter.predict_many(
        fit_units, [(n, np.repeat(base.x[None, :], len(g), 0), g) for n, g in zip(names, scans)])
    data_fit = adapter.data(fit_units)
    problems = []
    for name, grid, y in zip(names, scans, scanned):
        rss = np.where(np.isfinite(y).all(axis=1), np.sum((y - data_fit) ** 2, axis=1), np.inf)
        problems.append(_problem(adapter, fit_units, name, np.append(base.x, grid[np.argmin(rss)])))
    p = len(adapter.base_names)

    def predict_all(batches):
        return adapter.predict_many(fit_units, [(names[k], X[:, :p], X[:, p]) for k, X in batches])

    # A relative RSS gain below 1e-4 per step is immaterial to every decision made here.
    fitted = fit_lockstep(problems, predict_all, max_iterations=15, rtol=1e-4)
    held_predictions = adapter.predict_many(
        held_units, [(name, r.x[None, :p], r.x[p:]) for name, r in zip(names, fitted)])
    held_data = adapter.data(held_units)
    blocks = time_blocks([adapter.data([u]).size for u in fit_units])
    refits = {}
    for name, result, y_held in zip(names, fitted, held_predictions):
        held = _Held(held_data - y_held[0], y_held[0])
        strength, sd = result.value(name), robust_stderr(result, name, blocks)
        ci = (strength - 1.959964 * sd, strength + 1.959964 * sd)
        decision = decide(base_held.rss, float(held.residual @ held.residual), held.residual.size,
                          adapter.sigma, strength, ci, classes[name].allowed)
        refits[name] = (result, held, decision, sd, ci)
    steps.update(len(names))
    steps.close()

    # What the held-out levels can show of each candidate (decide.heldout_information), from
    # the interval the decision uses.
    n_fit_values, n_held_values = adapter.data(fit_units).size, held_data.size
    ranking = []
    for name in adapter.candidates:
        result, held, decision, sd, ci = refits[name]
        s = screens[name]
        info = heldout_information(result.value(name), sd, n_fit_values, [n_held_values],
                                   n_fit_values + n_held_values)
        ranking.append({
            "effect": name,
            "score": decision.heldout_reduction,
            "screen_score_nR2": s.score,
            "screen_r2": s.r_squared,
            "screen_strength": s.strength_step,
            "strength": result.value(name),
            "ci95": list(ci),
            "error": relative_rms(result.residual, adapter.data(fit_units)),
            "heldout_error": relative_rms(held.residual, adapter.data(held_units)),
            "delta_aicc": result.aicc - base.aicc,
            "heldout_excess_explained": decision.excess_explained,
            "heldout_chi2_drop": decision.heldout_chi2_drop,
            "heldout_chi2_left": decision.heldout_chi2_left,
            "expected_heldout_chi2_drop": None if info is None else info.expected_chi2_drop,
            "expected_heldout_chi2_drop_sd": None if info is None else info.expected_chi2_drop_sd,
            "detectable_strength": None if info is None else info.detectable_strength,
            "accepted": decision.accepted,
            "rejected_because": list(decision.reasons),
        })
    ranking.sort(key=lambda r: (r["accepted"], r["score"]), reverse=True)
    accepted = [r["effect"] for r in ranking if r["accepted"]]
    missing = accepted[0] if accepted else None
    chosen = add or missing
    with_effect = None
    curves = {"baseline": adapter.curves(fit_units + held_units,
                                         np.concatenate([base.prediction, base_held.prediction]))}
    if chosen is not None:
        result, held, decision, _, ci = refits[chosen]
        with_effect = {
            "effect": chosen,
            "strength": result.value(chosen),
            "ci95": list(ci),
            **_errors(adapter, result, fit_units),
            "heldout_error": relative_rms(held.residual, adapter.data(held_units)),
            "heldout_chi2_per_dof": chi2_per_dof(held.residual, adapter.sigma, 0),
            "parameters": dict(zip(result.names, map(float, result.x))),
            "accepted": decision.accepted,
            "added_by_user": add is not None,
            "localise": adapter.localise(fit_units, result.residual),
        }
        curves["with_effect"] = adapter.curves(
            fit_units + held_units, np.concatenate([result.prediction, held.prediction]))
    return {
        "model": adapter.model,
        "baseline": baseline,
        "ranking": ranking,
        "missing_effect": missing,
        "with_effect": with_effect,
        "decision_rule": RULE,
        "_curves": curves,
    }
