"""The elephant diagnosis: backbone trajectories in, report dict (DESIGN.md report.json) out.

Contract: :func:`run_elephant_loop(backbone, add=None)` returns the same dict shape as the
human loop (:func:`datagen.diagnosis.loop.run_loop`), so one writer makes report.json,
report.md, the PNGs and the recording. It never sees anything but the backbone file.

The model under test is the paper's rod trunk (seed 001) with its calibrated uniform
apparent modulus. Forces are never measured, so each trial's force programme is a nuisance
fitted to that trial: the nine numbers of the reaching synergy
(:mod:`datagen.elephant.synergy`), by forward simulation against the measured centres
(:mod:`datagen.diagnosis.elephant_fit`). Steps:

1. **Calibrate and compare.** Fit every trial's programme under the baseline; errors on the
   fitting trials and on the held-out trials (every fourth); residuals by trial, section
   and time, and their trend along the trunk.
2. **Screen.** The LM score test of each candidate's strength with the programmes profiled
   out: the strength's sensitivity column, made orthogonal to the programmes' columns.
3. **Refit** each candidate: one strength shared by the fitting trials, jointly with their
   programmes (Gauss-Newton standard deviation for the 95 % interval); a candidate that
   cannot catch up with the leader stops early and is flagged ``refit_stopped_behind``.
4. **Decide on held-out trials**: their programmes are refitted with the strength fixed at
   the value the fitting trials gave (started from the best of the baseline's numbers,
   those numbers moved as the candidate moved the fitting trials', and the bump grid), and
   :func:`datagen.diagnosis.decide.decide` judges the held-out misfit (the same rule as for
   the human model). The leading candidate (best fit among those with a physical,
   significantly non-zero strength) is then judged with every trial held out once, in
   folds (:mod:`datagen.diagnosis.elephant_heldout`), when the primary split rejects it; its
   decision then pools all folds.
5. **Say what the trials could show**: each ranking entry gets the held-out chi^2 drop its
   fit's information predicts and the strength that every trial held out once could
   detect (:func:`datagen.diagnosis.decide.heldout_information`, each trial weighed by
   its own profiled information at the fitted strength).

Why held-out programmes are refitted: a programme belongs to one reach, so no fitted
programme can carry over; what carries over, and is tested, is the trunk's physics.
"""

from __future__ import annotations

import os
from functools import lru_cache

import numpy as np
from tqdm import tqdm

from datagen.diagnosis.decide import RULE, decide, estimate_reasons, heldout_information
from datagen.diagnosis.elephant_fit import (EffectProblem, best_start, fit_programmes, fit_strengths,
                                            linearise, profiled_numbers, strength_information)
from datagen.diagnosis.elephant_heldout import (HELDOUT_EVERY, crossvalidate, grid_start, other_folds,
                                                transferred_start)
from datagen.diagnosis.elephant_sim import RUNS, MeasuredTrial, parallel_reaches
from datagen.diagnosis.metrics import chi2_per_dof, linear_trend, noise_sd_from_differences, relative_rms
from datagen.diagnosis.threads import single_thread_blas
from datagen.effects import make_effect
from datagen.elephant.dynamics import CONTROL_HZ
from datagen.elephant.synergy import SYNERGY_NAMES
from datagen.elephant.trunk import ElephantTrunk
from datagen.errors import InputError

CANDIDATES = ("stiffness_gradient", "tissue_viscosity", "anisotropic_stiffness")
NOISE_FLOOR_M = 1e-4  # below this the file's own resolution, not markers, limits the fit


@lru_cache(maxsize=64)
def trunk_with(effect: str | None, strength: float) -> ElephantTrunk:
    if effect is None or strength == 0.0:
        return ElephantTrunk()
    return ElephantTrunk(effects=(make_effect(effect, strength, model="elephant"),))


def measured_trials(backbone) -> list[MeasuredTrial]:
    """The loader's trials on the control grid (t from 0 at CONTROL_HZ), checked."""
    out = []
    for tr in backbone.trials:
        t = tr.t_s - tr.t_s[0]
        if tr.positions_m.shape[1] != 10:
            raise InputError(f"trial {tr.trial}: the elephant diagnosis needs the 10 section centres")
        if not np.allclose(np.diff(t), 1.0 / CONTROL_HZ, rtol=1e-3, atol=1e-9):
            raise InputError(f"trial {tr.trial}: backbones must be sampled at {CONTROL_HZ:g} Hz "
                             "(the rod model's control rate); resample first")
        if t.size < 20:
            raise InputError(f"trial {tr.trial}: {t.size} samples; at least 0.2 s is needed")
        out.append(MeasuredTrial(tr.trial, tr.movement_class, t, tr.positions_m))
    if len(out) < 3:
        raise InputError(f"the elephant diagnosis needs at least 3 trials (2 to fit, 1 held out); got {len(out)}")
    return out


def split(trials) -> tuple[list[int], list[int]]:
    held = [k for k in range(len(trials)) if (k + 1) % HELDOUT_EVERY == 0] or [len(trials) - 1]
    return [k for k in range(len(trials)) if k not in held], held


def localise(trials, ks, fit, sigma) -> dict:
    """Residuals by trial, section and time window, and the trend of the section error
    along the trunk (a model too stiff or too soft distally leaves a trend)."""
    per_trial, by_section = [], np.zeros(10)
    windows = np.zeros(8)
    count = 0
    for k, model in zip(ks, fit.centres_m):
        tr = trials[k]
        resid = tr.centres_m - model
        err = np.linalg.norm(resid, axis=2)  # (n_t, 10)
        per_trial.append({"trial": tr.name, "movement_class": tr.movement_class,
                          "relative_rms": relative_rms(resid.ravel(), tr.centres_m.ravel()),
                          "rms_mm": float(np.sqrt(np.mean(resid**2)) * 1e3),
                          "chi2_per_sample": float(np.mean((resid / sigma) ** 2)),
                          "tip_rms_mm": float(np.sqrt(np.mean(err[:, -1] ** 2) / 3) * 1e3)})
        by_section += np.sum(resid**2, axis=(0, 2))
        windows += [np.sum(c**2) for c in np.array_split(resid, 8, axis=0)]
        count += err.shape[0]
    section_rms = np.sqrt(by_section / (3 * count)) * 1e3
    trend = linear_trend(np.arange(1, 11, dtype=float), section_rms)
    return {"per_trial": per_trial,
            "residual_rms_by_section_mm": [float(v) for v in section_rms],
            "section_trend": trend,
            "residual_rms_by_time_window_mm": [float(v) for v in np.sqrt(windows / (30 * count / 8)) * 1e3],
            "worst_section": int(np.argmax(section_rms) + 1),
            "worst_trial": max(per_trial, key=lambda p: p["chi2_per_sample"])["trial"] if per_trial else None}


def curves(trials, ks, fit, heldout) -> list[dict]:
    """Per trial: the tip's distance from where it started, measured and model (mm)."""
    out = []
    for k, model in zip(ks, fit.centres_m):
        tr = trials[k]
        out.append({"label": f"{tr.name} ({tr.movement_class})", "t_s": tr.t_s,
                    "measured": np.linalg.norm(tr.centres_m[:, -1] - tr.centres_m[0, -1], axis=1),
                    "model": np.linalg.norm(model[:, -1] - tr.centres_m[0, -1], axis=1),
                    "signal": "tip travel", "plot_scale": 1e3, "plot_unit": "mm",
                    "heldout": k in heldout})
    return out


def _errors(trials, ks, fit, sigma, n_params) -> dict:
    resid = np.concatenate(fit.residual)
    data = np.concatenate([trials[k].centres_m.ravel() for k in ks])
    rss = float(resid @ resid)
    return {"error": relative_rms(resid, data),
            "chi2_per_dof": chi2_per_dof(resid, sigma, n_params),
            "excess_rms_mm": float(np.sqrt(max(rss / resid.size - sigma**2, 0.0)) * 1e3),
            "rss_m2": rss}


def _crossvalidate_leader(trials, fit_k, held_k, names, refits, problems, classes, base, base_held,
                          base_trunk, sigma) -> dict | None:
    """Where the primary split cannot accept the leading candidate, judge it with every
    trial held out once; replaces its decision in ``refits`` and returns what the report
    shows (None when there is nothing to judge again).

    The leader is the candidate that fits the fitting trials best among those whose strength
    is physical and whose interval excludes 0 (the others fail whatever the held-out data
    say). Why only the leader: each fold is one more joint refit, and only one effect is
    reported; the others keep the primary split's decision. Why only where the primary
    split rejects it: pooled over folds, what the programmes cannot fit grows with the
    number of values while the noise band grows with its square root, so a planted
    anisotropy of 0.25 that the primary split accepted lowered the pooled chi^2 by 162 and
    was still rejected for leaving 476 beyond noise (band 347), while the gradient, accepted
    on the primary split, then ranked first. The second look still asks a chi^2 drop of 25:
    on null data the primary split's held-out drops were -1.5 to 0, and over all four folds
    a plant too weak to show (0.004 s at 6 mm) changed the chi^2 by -1.2.
    """
    folds = other_folds(fit_k)
    plausible = []
    for name in names:
        refit = refits[name][0]
        if name in CANDIDATES and not estimate_reasons(refit.strength, refit.ci95, classes[name].allowed):
            plausible.append((refit.programmes.total_rss, name, refit.ci95))
    if not plausible or not folds:
        return None
    _, leader, ci = min(plausible)
    refit, held, primary, score, one_step = refits[leader]
    if primary.accepted:
        return None
    numbers = np.empty_like(base.numbers)
    numbers[fit_k], numbers[held_k] = refit.programmes.numbers, held.numbers
    fold_fits = crossvalidate(trials, folds, problems[leader], refit.strength, numbers, base,
                              base_trunk, sigma)
    rss_base = float(np.sum(base_held.rss)) + sum(f.base.total_rss for f in fold_fits)
    rss_with = float(np.sum(held.rss)) + sum(f.candidate.total_rss for f in fold_fits)
    n_values = sum(r.size for r in held.residual) + sum(r.size for f in fold_fits for r in f.candidate.residual)
    decision = decide(rss_base, rss_with, n_values, sigma, refit.strength, ci, classes[leader].allowed)
    refits[leader] = (refit, held, decision, score, one_step)
    data = np.concatenate([tr.centres_m.ravel() for tr in trials])
    return {
        "effect": leader,
        "folds": [{"heldout_units": [trials[k].name for k in held_k], "strength": refit.strength}]
                 + [{"heldout_units": [trials[k].name for k in f.held_k], "strength": f.strength}
                    for f in fold_fits],
        "heldout_error_baseline": float(np.sqrt(rss_base / np.sum(data**2))),
        "heldout_error_with_effect": float(np.sqrt(rss_with / np.sum(data**2))),
        "heldout_chi2_drop": decision.heldout_chi2_drop,
        "heldout_excess_explained": decision.excess_explained,
        "heldout_chi2_left": decision.heldout_chi2_left,
        "n_values": int(n_values),
        "accepted": decision.accepted,
        "rejected_because": list(decision.reasons),
    }


def _trial_information(trials, fit_k, held_k, names, problems, refits) -> dict[str, list[float]]:
    """Each trial's information on each candidate's strength at its fitted value, with the
    trial's programme profiled out (one batch: the strength's column on every trial, at the
    numbers of its fit under that strength). Why per trial: the reaches differ, and one
    held-out reach can show several times less of an effect than its share of the values;
    why at the fitted strength: the stiffness effects grow far from linear. Measured on one
    short held-out reach, a planted gradient of 0.5 lowered the chi^2 by 1548; the
    information at strength 0 predicted 152, at the fitted strength 258. The figure is a
    statement about weak effects, where it held (docs/diagnosis.md)."""
    rows, trunks, numbers, shifted, jac = [], [], [], [], []
    for name in names:
        refit, held = refits[name][0], refits[name][1]
        theta, problem = refit.strength, problems[name]
        for ks, fit in ((fit_k, refit.programmes), (held_k, held)):
            for i, k in enumerate(ks):
                rows.append(trials[k])
                trunks.append(problem.trunk_at(theta))
                numbers.append(fit.numbers[i])
                shifted.append((problem.trunk_at(theta + problem.step_at(theta)), problem.step_at(theta)))
                jac.append((k, fit.jacobian[i]))
    _, _, _, cols = linearise(rows, trunks, np.array(numbers), shifted, numbers_jacobian=False)
    out, n = {}, len(trials)
    for q, name in enumerate(names):
        info = [0.0] * n
        for (k, J), col in zip(jac[q * n:(q + 1) * n], cols[q * n:(q + 1) * n]):
            info[k] = strength_information([J], [col])[1]
        out[name] = info
    return out


def run_elephant_loop(backbone, add: str | None = None, progress: bool = True,
                      workers: int | None = None) -> dict:
    trials = measured_trials(backbone)
    with single_thread_blas(), parallel_reaches(workers if workers else min(2, os.cpu_count() or 1)):
        return _run(trials, add, progress)


def _run(trials, add, progress) -> dict:
    fit_k, held_k = split(trials)
    names = list(CANDIDATES) + ([add] if add is not None and add not in CANDIDATES else [])
    classes = {n: type(make_effect(n, 0.0, model="elephant")) for n in names}
    per_trial_sd = [noise_sd_from_differences(t.centres_m[:, 1:], axis=0) for t in trials]
    sigma = max(float(np.sqrt(np.mean(np.square(per_trial_sd)))), NOISE_FLOOR_M)
    steps = tqdm(total=3 + 2 * len(names), desc="diagnose elephant", disable=not progress, leave=False)
    base_trunk = trunk_with(None, 0.0)
    runs_before = RUNS["reaches"]
    base = fit_programmes(trials, [base_trunk] * len(trials), grid_start(trials, base_trunk))
    base_fit, base_held = base.subset(fit_k), base.subset(held_k)
    n_free = base.numbers.shape[1]
    steps.update(2)
    baseline = {
        **_errors(trials, fit_k, base_fit, sigma, n_free * len(fit_k)),
        "parameters": {"youngs_modulus_Pa": float(np.mean(base_trunk.rod_youngs_modulus_Pa))},
        "force_programmes": {trials[k].name: dict(zip(SYNERGY_NAMES, map(float, base.numbers[k])))
                             for k in range(len(trials))},
        "noise_sd": sigma,
        "fit_units": [trials[k].name for k in fit_k],
        "heldout_units": [trials[k].name for k in held_k],
        "localise": localise(trials, fit_k, base_fit, sigma),
    }  # the held-out figures follow the held-out refit below
    fit_trials, held_trials = [trials[k] for k in fit_k], [trials[k] for k in held_k]

    # Screen: LM score of each strength with the programmes profiled out (one batch).
    hs = {name: 0.05 * classes[name].typical for name in names}
    problems = {name: EffectProblem(lambda th, n=name: trunk_with(n, th), hs[name], classes[name].allowed)
                for name in names}
    shifted = [(problems[n].trunk_at(hs[n]), hs[n]) for n in names for _ in fit_k]
    _, _, _, columns = linearise(fit_trials * len(names), [base_trunk] * (len(names) * len(fit_k)),
                                 np.tile(base_fit.numbers, (len(names), 1)), shifted, numbers_jacobian=False)
    screens = {}
    for q, name in enumerate(names):
        perps, den = strength_information(base_fit.jacobian, columns[q * len(fit_k):(q + 1) * len(fit_k)])
        num = sum(p @ r for p, r in zip(perps, base_fit.residual))
        screens[name] = (num**2 / (sigma**2 * den) if den > 0 else 0.0, num / den if den > 0 else 0.0)
    steps.update(len(names))

    # Refit every candidate with its strength freed, jointly with the fitting trials'
    # programmes, started at half the screen's one-step estimate when that is on the
    # allowed side (else at half the typical strength): the score's linear extrapolation overshoots stiffness
    # effects, and past the optimum the softened trunk's reaches turn violent (started at
    # the one-step estimate, a planted gradient of 0.5 was refitted at 0.67 with a misfit
    # worse than the baseline's); approached from below the profile stays smooth.
    starts = [float(np.clip(0.5 * screens[n][1] if screens[n][1] > 0 else 0.5 * classes[n].typical,
                            *classes[n].allowed)) for n in names]
    # Each trial's numbers start from the better of the baseline's and the baseline's moved
    # by their linear answer to the start strength (the screen's profile). With the
    # baseline's numbers alone, the start misfit of a short-reach anisotropy plant was 4.4
    # times the baseline's, and its refit stalled above the baseline (seed 5 of the tests).
    nf = len(fit_k)
    start_trunks = [problems[n].trunk_at(th) for n, th in zip(names, starts) for _ in fit_k]
    profiled = [profiled_numbers(base_fit.numbers, base_fit.jacobian, columns[q * nf:(q + 1) * nf], starts[q])
                for q in range(len(names))]
    chosen_numbers = best_start(fit_trials * len(names), start_trunks,
                                [np.tile(base_fit.numbers, (len(names), 1)), np.concatenate(profiled)])
    refit_list = fit_strengths(fit_trials, [problems[n] for n in names], starts, base_fit, sigma,
                               start_numbers=[chosen_numbers[q * nf:(q + 1) * nf] for q in range(len(names))])
    # Held out: each candidate's strength fixed, the held-out programmes refitted; the
    # baseline's held-out programmes are refitted alongside, with the same iterations, so
    # that no candidate wins by merely getting more of them. A candidate's held-out fit
    # starts from the best of three points, as the baseline's started from the best of its
    # grid: the baseline's held-out numbers, those numbers moved by the mean change the
    # candidate's refit made to the fitting trials of the same movement class, and the grid
    # start under the candidate's trunk. Why: a strong stiffness effect can need programmes
    # far from the baseline's; started from the baseline's numbers only, a planted gradient
    # of 0.5, refitted at 0.495, left one held-out trial at chi^2 1.30 per sample against
    # 0.98 from its grid start, and the right effect was rejected.
    nh = len(held_k)
    cand_trunks = [trunk_with(n, r.strength) for n, r in zip(names, refit_list) for _ in held_k]
    moved = np.concatenate([transferred_start(trials, fit_k, held_k, base.numbers, r.programmes.numbers)
                            for r in refit_list])
    cand_start = best_start(held_trials * len(names), cand_trunks,
                            [np.tile(base_held.numbers, (len(names), 1)), moved,
                             grid_start(held_trials * len(names), cand_trunks)])
    held_all = fit_programmes(held_trials * (len(names) + 1), [base_trunk] * nh + cand_trunks,
                              np.vstack([base_held.numbers, cand_start]))
    base_held = held_all.subset(list(range(nh)))
    held_list = [held_all.subset(list(range((q + 1) * nh, (q + 2) * nh))) for q in range(len(names))]
    base_held_err = _errors(trials, held_k, base_held, sigma, n_free * nh)
    baseline.update({
        "heldout_error": base_held_err["error"],
        "heldout_excess_rms_mm": base_held_err["excess_rms_mm"],
        "heldout_chi2_per_dof": base_held_err["chi2_per_dof"],
        "localise_heldout": localise(trials, held_k, base_held, sigma),
    })
    refits = {}
    for name, refit, held in zip(names, refit_list, held_list):
        decision = decide(float(np.sum(base_held.rss)), float(np.sum(held.rss)),
                          sum(r.size for r in held.residual), sigma, refit.strength,
                          refit.ci95, classes[name].allowed)
        refits[name] = (refit, held, decision, *screens[name])
    steps.update(len(names))
    crossvalidation = _crossvalidate_leader(trials, fit_k, held_k, names, refits, problems, classes,
                                            base, base_held, base_trunk, sigma)
    trial_information = _trial_information(trials, fit_k, held_k, names, problems, refits)
    steps.update(1)
    steps.close()

    # What the held-out data can show of each candidate (decide.heldout_information, with
    # each trial's profiled information at the fitted strength): on the design it was judged on
    # (the primary split, or every fold for the leader), and with every trial held out
    # once, the most this diagnosis does.
    ranking = []
    for name in names:
        refit, held, decision, score, one_step = refits[name]
        err = _errors(trials, fit_k, refit.programmes, sigma, n_free * len(fit_k) + 1)
        held_err = _errors(trials, held_k, held, sigma, n_free * len(held_k))
        folded = crossvalidation is not None and crossvalidation["effect"] == name
        info = trial_information[name]
        every_fold = [sum(info[k] for k in fold) for fold in [held_k] + other_folds(fit_k)]
        fit_info = sum(info[k] for k in fit_k)
        judged = heldout_information(refit.strength, refit.strength_sd, fit_info,
                                     every_fold if folded else every_fold[:1], sum(info))
        limit = heldout_information(refit.strength, refit.strength_sd, fit_info, every_fold, sum(info))
        ranking.append({
            "effect": name, "score": decision.heldout_reduction, "screen_score_nR2": score,
            "screen_strength": one_step, "strength": refit.strength,
            "ci95": list(refit.ci95),
            "error": err["error"], "excess_rms_mm": err["excess_rms_mm"],
            "heldout_error": held_err["error"], "heldout_excess_rms_mm": held_err["excess_rms_mm"],
            "heldout_chi2_per_dof": held_err["chi2_per_dof"],
            # AIC difference with the noise known: chi^2 change plus 2 per added parameter.
            "delta_aicc": (err["rss_m2"] - baseline["rss_m2"]) / sigma**2 + 2.0,
            "heldout_excess_explained": decision.excess_explained,
            "heldout_chi2_drop": decision.heldout_chi2_drop,
            "heldout_chi2_left": decision.heldout_chi2_left,
            "accepted": decision.accepted, "rejected_because": list(decision.reasons),
            # the decision fields above pool every fold for the leading candidate
            "crossvalidated": folded,
            "expected_heldout_chi2_drop": None if judged is None else judged.expected_chi2_drop,
            "expected_heldout_chi2_drop_sd": None if judged is None else judged.expected_chi2_drop_sd,
            "detectable_strength": None if limit is None else limit.detectable_strength,
            "refit_stopped_behind": refit.stopped_behind,
        })
    # Accepted candidates first (the held-out decision), then by how much of the fitting
    # trials' misfit the refit removes: with only a few held-out reaches, the fitting
    # trials' chi^2 separates close rivals (a gradient against anisotropy) far better.
    ranking.sort(key=lambda r: (r["accepted"], -r["delta_aicc"]), reverse=True)
    ranking = [r for r in ranking if r["effect"] in CANDIDATES] + \
              [r for r in ranking if r["effect"] not in CANDIDATES]
    accepted = [r["effect"] for r in ranking if r["accepted"] and r["effect"] in CANDIDATES]
    missing = accepted[0] if accepted else None
    chosen = add or missing
    curves_out = {"baseline": curves(trials, fit_k, base_fit, held_k) + curves(trials, held_k, base_held, held_k)}
    with_effect = None
    if chosen is not None:
        refit, held, decision, _, _ = refits[chosen]
        row = next(r for r in ranking if r["effect"] == chosen)
        with_effect = {
            "effect": chosen, "strength": refit.strength, "ci95": row["ci95"],
            **_errors(trials, fit_k, refit.programmes, sigma, n_free * len(fit_k) + 1),
            "heldout_error": row["heldout_error"], "heldout_excess_rms_mm": row["heldout_excess_rms_mm"],
            "heldout_chi2_per_dof": row["heldout_chi2_per_dof"],
            "parameters": {chosen: refit.strength},
            "accepted": decision.accepted, "added_by_user": add is not None,
            "localise": localise(trials, fit_k, refit.programmes, sigma),
        }
        curves_out["with_effect"] = curves(trials, fit_k, refit.programmes, held_k) + curves(trials, held_k, held, held_k)
    return {
        "model": "elephant", "baseline": baseline, "ranking": ranking,
        "missing_effect": missing, "with_effect": with_effect,
        "force_model": "reaching synergy: nine numbers per trial, fitted by forward simulation "
                       "(datagen.elephant.synergy)",
        "n_simulations": int(RUNS["reaches"] - runs_before),
        "decision_rule": RULE,
        "crossvalidation": crossvalidation,
        "_curves": curves_out,
    }
