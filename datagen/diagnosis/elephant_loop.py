"""The elephant diagnosis: backbone trajectories in, report dict (docs/diagnosis.md report.json) out.

Contract: :func:`run_elephant_loop(backbone, add=None)` returns the dict of
:func:`trunklab.datagen.diagnosis.core.run_diagnosis`, as the human loop does
(:func:`trunklab.datagen.diagnosis.loop.run_loop`), so one writer makes report.json,
report.md, the PNGs and the recording; its own keys are ``force_model``, ``n_simulations``
and ``crossvalidation``. It never sees anything but the backbone file. This module is the
elephant family of the core: it says how the trunk is fitted; the core decides, ranks and
assembles. The candidates are every registered elephant effect that does not opt out
(:func:`trunklab.datagen.effects.base.diagnosis_candidates`), a user's plug-in included.

The model under test is the paper's rod trunk (seed 001) with its calibrated uniform
apparent modulus, or the baseline a ``trunklab calibrate elephant`` file gives
(``baseline``: :class:`~trunklab.datagen.diagnosis.elephant_baseline.ElephantBaseline`);
``baseline_reference`` in the report says which, and how far it is from these data. Forces are never measured, so each trial's force programme is a nuisance
fitted to that trial: the eleven numbers of the reaching synergy
(:mod:`trunklab.datagen.elephant.synergy`), by forward simulation against the measured centres
(:mod:`trunklab.datagen.diagnosis.elephant_fit`). Steps:

1. **Calibrate and compare.** Fit every trial's programme under the baseline; errors on the
   fitting trials and on the held-out trials (every fourth); residuals by trial, section
   and time, and their trend along the trunk.
2. **Screen.** The LM score test of each candidate's strength with the programmes profiled
   out: the strength's sensitivity column, made orthogonal to the programmes' columns.
3. **Refit** each candidate: one strength shared by the fitting trials, jointly with their
   programmes (for the 95 % interval the largest of the Gauss-Newton standard deviation,
   it scaled by the fit's chi^2/dof, and the per-reach sandwich:
   :func:`trunklab.datagen.diagnosis.elephant_fit.misfit_robust_sd`); a candidate that
   cannot catch up with the leader stops early and is flagged ``refit_stopped_behind``.
4. **Decide on held-out trials**: their programmes are refitted with the strength fixed at
   the value the fitting trials gave (started from the best of the baseline's numbers,
   those numbers moved as the candidate moved the fitting trials', and the bump grid), and
   :func:`trunklab.datagen.diagnosis.decide.decide` judges the held-out misfit (the same rule as for
   the human model). The leading candidate (best fit among those with a physical,
   significantly non-zero strength) is then judged with every trial held out once, in
   folds (:mod:`trunklab.datagen.diagnosis.elephant_heldout`), when the primary split rejects it; its
   decision then pools all folds.
5. **Say what the trials could show**: each ranking entry gets the held-out chi^2 drop its
   fit's information predicts and the strength that every trial held out once could
   detect (:func:`trunklab.datagen.diagnosis.decide.heldout_information`, each trial weighed by
   its own profiled information at the fitted strength).

Why held-out programmes are refitted: a programme belongs to one reach, so no fitted
programme can carry over; what carries over, and is tested, is the trunk's physics.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from trunklab.datagen.diagnosis.core import CandidateFit, Screen, run_diagnosis
from trunklab.datagen.diagnosis.decide import estimate_reasons, heldout_information
from trunklab.datagen.diagnosis.elephant_baseline import ElephantBaseline
from trunklab.datagen.diagnosis.elephant_bounds import programme_bound_warnings
from trunklab.datagen.diagnosis.elephant_fit import (EffectProblem, ProgrammeFit, StrengthFit, best_start,
                                                     fit_programmes, fit_strengths, linearise,
                                                     profiled_numbers, strength_information)
from trunklab.datagen.diagnosis.elephant_heldout import (HELDOUT_EVERY, crossvalidate, fit_from_grid, grid_starts,
                                                         other_folds,
                                                         transferred_start)
from trunklab.datagen.diagnosis.elephant_sim import RUNS, MeasuredTrial, parallel_reaches
from trunklab.datagen.diagnosis.metrics import chi2_per_dof, linear_trend, noise_sd_from_differences, relative_rms
from trunklab.datagen.diagnosis.outcome import HeldoutFigures, WithEffect
from trunklab.datagen.diagnosis.stepwise import step_entry
from trunklab.datagen.diagnosis.threads import single_thread_blas
from trunklab.datagen.effects import make_effect
from trunklab.datagen.effects.base import diagnosis_candidates
from trunklab.datagen.elephant.dynamics import CONTROL_HZ
from trunklab.datagen.elephant.synergy import SYNERGY_NAMES
from trunklab.datagen.elephant.trunk import ElephantTrunk
from trunklab.datagen.errors import InputError

NOISE_FLOOR_M = 1e-4  # below this the file's own resolution, not markers, limits the fit
PAPER = ElephantBaseline()


@lru_cache(maxsize=64)
def trunk_with(effect: str | None, strength: float, baseline: ElephantBaseline = PAPER) -> ElephantTrunk:
    """The baseline trunk (the paper's, or a calibrated one) with one effect at ``strength``."""
    if effect is None or strength == 0.0:
        return baseline.trunk()
    return baseline.trunk(effects=(make_effect(effect, strength, model="elephant"),))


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


def fit_figures(trials, ks, fit: ProgrammeFit, sigma: float, n_params: int) -> dict:
    """Relative RMS, chi^2/dof, the RMS beyond the noise (mm) and the RSS of trials ``ks``."""
    resid = np.concatenate(fit.residual)
    data = np.concatenate([trials[k].centres_m.ravel() for k in ks])
    rss = float(resid @ resid)
    return {"error": relative_rms(resid, data),
            "chi2_per_dof": chi2_per_dof(resid, sigma, n_params),
            "excess_rms_mm": float(np.sqrt(max(rss / resid.size - sigma**2, 0.0)) * 1e3),
            "rss_m2": rss}


def noise_sd(trials) -> float:
    """The marker noise of one coordinate: the RMS over trials of the robust sd of each
    trial's second differences in time (section centres 2-10), floored at
    :data:`NOISE_FLOOR_M`."""
    per_trial_sd = [noise_sd_from_differences(t.centres_m[:, 1:], axis=0) for t in trials]
    return max(float(np.sqrt(np.mean(np.square(per_trial_sd)))), NOISE_FLOOR_M)


@dataclass(frozen=True, eq=False)
class ElephantRefit:
    """A candidate's own fit objects: the joint fit of the fitting trials (strength and
    programmes), the held-out trials' programmes refitted at that strength, and the figures
    of both."""

    fit: StrengthFit
    held: ProgrammeFit
    figures: dict  # fit_figures of the fitting trials
    heldout_figures: dict  # fit_figures of the held-out trials


class UnreachableStart(Exception):
    """Trials that no force programme could start: every run from their start posture
    failed (our static solver found no equilibrium), so they have no fit at all."""

    def __init__(self, names: list[str]):
        super().__init__(", ".join(names))
        self.names = names


UNREACHABLE_REASON = ("no force programme of the synergy gives a start posture that the rod model's "
                      "static solver can reach (static equilibrium did not converge)")


def run_elephant_loop(backbone, add: str | None = None, progress: bool = True,
                      workers: int | None = None, baseline: ElephantBaseline | None = None) -> dict:
    """The report dict (module docstring). Trials whose every run fails at the start posture
    are left out, and named in ``unreachable_trials`` and the warnings; with fewer than 3
    left, an :class:`InputError` names them."""
    trials, dropped = measured_trials(backbone), []
    with single_thread_blas(), parallel_reaches(workers if workers else min(2, os.cpu_count() or 1)):
        while True:
            try:
                report = run_diagnosis(ElephantDiagnosis(trials, baseline or PAPER), add, progress)
                break
            except UnreachableStart as exc:
                dropped += exc.names
                trials = [t for t in trials if t.name not in exc.names]
                if len(trials) < 3:
                    raise InputError(f"trial(s) {', '.join(dropped)}: {UNREACHABLE_REASON}; "
                                     f"{len(trials)} trial(s) left, the diagnosis needs 3") from None
    report["unreachable_trials"] = [{"trial": name, "reason": UNREACHABLE_REASON} for name in dropped]
    report["warnings"] = ([f"trial {name} left out: {UNREACHABLE_REASON}" for name in dropped]
                          + programme_bound_warnings(report["baseline"].get("force_programmes", {})))
    # One effect at most: the elephant diagnosis is not run step by step (each step would be
    # a whole refit of every reach's programme); the list has the human report's shape.
    missing = report["missing_effect"]
    report["missing_effects"] = [] if missing is None else [step_entry(report, missing, [], False)]
    return report


class ElephantDiagnosis:
    """The elephant family of :func:`trunklab.datagen.diagnosis.core.run_diagnosis`: one
    file's reaches, their programme fits and the report fields."""

    model = "elephant"

    def __init__(self, trials: list[MeasuredTrial], baseline: ElephantBaseline = PAPER):
        self.trials = trials
        self.reference = baseline
        self.fit_k, self.held_k = split(trials)
        self.candidates = diagnosis_candidates("elephant")
        self.sigma = noise_sd(trials)
        self.base_trunk = trunk_with(None, 0.0, baseline)
        self.crossvalidation: dict | None = None

    def fit_baseline(self) -> None:
        trials, fit_k, held_k, sigma = self.trials, self.fit_k, self.held_k, self.sigma
        self.runs_before = RUNS["reaches"]
        self.base = fit_from_grid(trials, [self.base_trunk] * len(trials), sigma)
        unreachable = [trials[k].name for k in range(len(trials)) if not np.isfinite(self.base.rss[k])]
        if unreachable:
            raise UnreachableStart(unreachable)
        self.base_fit, self.base_held = self.base.subset(fit_k), self.base.subset(held_k)
        self.n_free = self.base.numbers.shape[1]
        self.baseline = {
            **fit_figures(trials, fit_k, self.base_fit, sigma, self.n_free * len(fit_k)),
            "parameters": {"youngs_modulus_Pa": float(np.mean(self.base_trunk.rod_youngs_modulus_Pa)),
                           **({} if self.reference.is_paper else self.reference.describe_numbers())},
            "force_programmes": {trials[k].name: dict(zip(SYNERGY_NAMES, map(float, self.base.numbers[k])))
                                 for k in range(len(trials))},
            "noise_sd": sigma,
            "fit_units": [trials[k].name for k in fit_k],
            "heldout_units": [trials[k].name for k in held_k],
            "localise": localise(trials, fit_k, self.base_fit, sigma),
        }  # the held-out figures follow the held-out refit (refit)

    def screen(self, names):
        """LM score of each strength with the programmes profiled out (one batch)."""
        fit_trials, nf = [self.trials[k] for k in self.fit_k], len(self.fit_k)
        self.classes = {n: type(make_effect(n, 0.0, model="elephant")) for n in names}
        hs = {name: 0.05 * self.classes[name].typical for name in names}
        self.problems = {name: EffectProblem(lambda th, n=name: trunk_with(n, th, self.reference), hs[name],
                                             self.classes[name].allowed) for name in names}
        shifted = [(self.problems[n].trunk_at(hs[n]), hs[n]) for n in names for _ in self.fit_k]
        _, _, _, columns = linearise(fit_trials * len(names), [self.base_trunk] * (len(names) * nf),
                                     np.tile(self.base_fit.numbers, (len(names), 1)), shifted,
                                     numbers_jacobian=False)
        self.columns = {name: columns[q * nf:(q + 1) * nf] for q, name in enumerate(names)}
        screens = {}
        for name in names:
            perps, den = strength_information(self.base_fit.jacobian, self.columns[name])
            num = sum(p @ r for p, r in zip(perps, self.base_fit.residual))
            screens[name] = Screen(num**2 / (self.sigma**2 * den) if den > 0 else 0.0,
                                   num / den if den > 0 else 0.0)
        return screens

    def _fit_strengths(self, names, screens) -> list[StrengthFit]:
        """Every candidate's strength freed, jointly with the fitting trials' programmes.

        Started at half the screen's one-step estimate when that is on the allowed side
        (else at half the typical strength): the score's linear extrapolation overshoots
        stiffness effects, and past the optimum the softened trunk's reaches turn violent
        (started at the one-step estimate, a planted gradient of 0.5 was refitted at 0.67
        with a misfit worse than the baseline's); approached from below the profile stays
        smooth. Each trial's numbers start from the better of the baseline's and the
        baseline's moved by their linear answer to the start strength (the screen's
        profile). With the baseline's numbers alone, the start misfit of a short-reach
        anisotropy plant was 4.4 times the baseline's, and its refit stalled above the
        baseline (seed 5 of the tests)."""
        base_fit, nf = self.base_fit, len(self.fit_k)
        fit_trials = [self.trials[k] for k in self.fit_k]
        starts = [float(np.clip(0.5 * screens[n].strength_step if screens[n].strength_step > 0
                                else 0.5 * self.classes[n].typical, *self.classes[n].allowed)) for n in names]
        start_trunks = [self.problems[n].trunk_at(th) for n, th in zip(names, starts) for _ in self.fit_k]
        profiled = [profiled_numbers(base_fit.numbers, base_fit.jacobian, self.columns[n], th)
                    for n, th in zip(names, starts)]
        chosen = best_start(fit_trials * len(names), start_trunks,
                            [np.tile(base_fit.numbers, (len(names), 1)), np.concatenate(profiled)])
        return fit_strengths(fit_trials, [self.problems[n] for n in names], starts, base_fit, self.sigma,
                             start_numbers=[chosen[q * nf:(q + 1) * nf] for q in range(len(names))])

    def _refit_heldout(self, names, strength_fits) -> list[ProgrammeFit]:
        """Each candidate's strength fixed, the held-out programmes refitted; the baseline's
        held-out programmes are refitted alongside, with the same iterations, so that no
        candidate wins by merely getting more of them (``base_held`` is replaced).

        A candidate's held-out fit starts from the best of four points, as the baseline's
        started from the best of its grid: the baseline's held-out numbers, those numbers
        moved by the mean change the candidate's refit made to the fitting trials of the
        same movement class, and the grid starts under the candidate's trunk (uniform and,
        for elongating reaches, localised radial contraction). Why: a strong
        stiffness effect can need programmes far from the baseline's; started from the
        baseline's numbers only, a planted gradient of 0.5, refitted at 0.495, left one
        held-out trial at chi^2 1.30 per sample against 0.98 from its grid start, and the
        right effect was rejected."""
        trials, fit_k, held_k, nh = self.trials, self.fit_k, self.held_k, len(self.held_k)
        held_trials = [trials[k] for k in held_k]
        trunks = [trunk_with(n, r.strength, self.reference) for n, r in zip(names, strength_fits) for _ in held_k]
        moved = np.concatenate([transferred_start(trials, fit_k, held_k, self.base.numbers, r.programmes.numbers)
                                for r in strength_fits])
        grid_uniform, grid_localised = grid_starts(held_trials * len(names), trunks)
        start = best_start(held_trials * len(names), trunks,
                           [np.tile(self.base_held.numbers, (len(names), 1)), moved, grid_uniform, grid_localised])
        held_all = fit_programmes(held_trials * (len(names) + 1), [self.base_trunk] * nh + trunks,
                                  np.vstack([self.base_held.numbers, start]))
        self.base_held = held_all.subset(list(range(nh)))
        held_figures = fit_figures(trials, held_k, self.base_held, self.sigma, self.n_free * nh)
        self.baseline.update({
            "heldout_error": held_figures["error"],
            "heldout_excess_rms_mm": held_figures["excess_rms_mm"],
            "heldout_chi2_per_dof": held_figures["chi2_per_dof"],
            "localise_heldout": localise(trials, held_k, self.base_held, self.sigma),
        })
        return [held_all.subset(list(range((q + 1) * nh, (q + 2) * nh))) for q in range(len(names))]

    def refit(self, names, screens):
        strength_fits = self._fit_strengths(names, screens)
        held_fits = self._refit_heldout(names, strength_fits)
        fits = {}
        for name, sfit, held in zip(names, strength_fits, held_fits):
            own = ElephantRefit(
                sfit, held, fit_figures(self.trials, self.fit_k, sfit.programmes, self.sigma,
                                        self.n_free * len(self.fit_k) + 1),
                fit_figures(self.trials, self.held_k, held, self.sigma, self.n_free * len(self.held_k)))
            fits[name] = CandidateFit(
                effect=name, strength=sfit.strength, strength_sd=sfit.strength_sd,
                allowed=self.classes[name].allowed, rss_fit=own.figures["rss_m2"],
                rss_fit_base=self.baseline["rss_m2"], heldout_rss=held.total_rss,
                heldout_rss_base=self.base_held.total_rss, n_heldout=sum(r.size for r in held.residual),
                error=own.figures["error"], heldout_error=own.heldout_figures["error"], own=own)
        return fits

    def second_look(self, fits, decisions):
        """Where the primary split cannot accept the leading candidate, judge it with every
        trial held out once; its decision is replaced, and ``crossvalidation`` says what the
        report shows (None when there is nothing to judge again).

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
        trials, fit_k, held_k = self.trials, self.fit_k, self.held_k
        folds = other_folds(fit_k)
        plausible = [(f.own.fit.programmes.total_rss, name) for name, f in fits.items()
                     if name in self.candidates and not estimate_reasons(f.strength, f.ci95, f.allowed)]
        if not plausible or not folds:
            return decisions
        leader = fits[min(plausible)[1]]
        if decisions[leader.effect].accepted:
            return decisions
        sfit, held = leader.own.fit, leader.own.held
        numbers = np.empty_like(self.base.numbers)
        numbers[fit_k], numbers[held_k] = sfit.programmes.numbers, held.numbers
        fold_fits = crossvalidate(trials, folds, self.problems[leader.effect], sfit.strength, numbers,
                                  self.base, self.base_trunk, self.sigma)
        rss_base = leader.heldout_rss_base + sum(f.base.total_rss for f in fold_fits)
        rss_with = leader.heldout_rss + sum(f.candidate.total_rss for f in fold_fits)
        n_values = leader.n_heldout + sum(r.size for f in fold_fits for r in f.candidate.residual)
        decision = replace(leader, heldout_rss=rss_with, heldout_rss_base=rss_base,
                           n_heldout=n_values).decide(self.sigma)
        data_ss = np.sum(np.concatenate([tr.centres_m.ravel() for tr in trials]) ** 2)
        self.crossvalidation = {
            "effect": leader.effect,
            "folds": [{"heldout_units": [trials[k].name for k in held_k], "strength": sfit.strength}]
                     + [{"heldout_units": [trials[k].name for k in f.held_k], "strength": f.strength}
                        for f in fold_fits],
            "heldout_error_baseline": float(np.sqrt(rss_base / data_ss)),
            "heldout_error_with_effect": float(np.sqrt(rss_with / data_ss)),
            "heldout_chi2_drop": decision.heldout_chi2_drop,
            "heldout_excess_explained": decision.excess_explained,
            "heldout_chi2_left": decision.heldout_chi2_left,
            "n_values": int(n_values),
            "accepted": decision.accepted,
            "rejected_because": list(decision.reasons),
        }
        return {**decisions, leader.effect: decision}

    def _trial_information(self, fits) -> dict[str, list[float]]:
        """Each trial's information on each candidate's strength at its fitted value, with the
        trial's programme profiled out (one batch: the strength's column on every trial, at the
        numbers of its fit under that strength). Why per trial: the reaches differ, and one
        held-out reach can show several times less of an effect than its share of the values;
        why at the fitted strength: the stiffness effects grow far from linear. Measured on one
        short held-out reach, a planted gradient of 0.5 lowered the chi^2 by 1548; the
        information at strength 0 predicted 152, at the fitted strength 258. The figure is a
        statement about weak effects, where it held (docs/diagnosis.md)."""
        rows, trunks, numbers, shifted, jac = [], [], [], [], []
        for name, f in fits.items():
            theta, problem = f.strength, self.problems[name]
            for ks, fit in ((self.fit_k, f.own.fit.programmes), (self.held_k, f.own.held)):
                for i, k in enumerate(ks):
                    rows.append(self.trials[k])
                    trunks.append(problem.trunk_at(theta))
                    numbers.append(fit.numbers[i])
                    shifted.append((problem.trunk_at(theta + problem.step_at(theta)), problem.step_at(theta)))
                    jac.append((k, fit.jacobian[i]))
        _, _, _, cols = linearise(rows, trunks, np.array(numbers), shifted, numbers_jacobian=False)
        out, n = {}, len(self.trials)
        for q, name in enumerate(fits):
            info = [0.0] * n
            for (k, J), col in zip(jac[q * n:(q + 1) * n], cols[q * n:(q + 1) * n]):
                info[k] = strength_information([J], [col])[1]
            out[name] = info
        return out

    def heldout_figures(self, fits):
        """Each trial weighed by its own profiled information at the fitted strength: the drop
        to expect on the design each candidate was judged on (the primary split, or every fold
        for the cross-validated leader), and the strength every trial held out once, the most
        this diagnosis does, could detect."""
        information = self._trial_information(fits)
        out = {}
        for name, f in fits.items():
            info = information[name]
            every_fold = [sum(info[k] for k in fold) for fold in [self.held_k] + other_folds(self.fit_k)]
            fit_info = sum(info[k] for k in self.fit_k)
            judged = heldout_information(f.strength, f.strength_sd, fit_info,
                                         every_fold if self._crossvalidated(name) else every_fold[:1], sum(info))
            limit = heldout_information(f.strength, f.strength_sd, fit_info, every_fold, sum(info))
            out[name] = HeldoutFigures.from_information(judged, limit)
        return out

    def _crossvalidated(self, name: str) -> bool:
        return self.crossvalidation is not None and self.crossvalidation["effect"] == name

    def candidate_fields(self, fit):
        own = fit.own
        return {"excess_rms_mm": own.figures["excess_rms_mm"],
                "heldout_excess_rms_mm": own.heldout_figures["excess_rms_mm"],
                "heldout_chi2_per_dof": own.heldout_figures["chi2_per_dof"],
                # the decision fields pool every fold for the cross-validated leader
                "crossvalidated": self._crossvalidated(fit.effect),
                "refit_stopped_behind": own.fit.stopped_behind,
                "strength_sd_parts": own.fit.sd_parts}

    def baseline_summary(self):
        return self.baseline

    def with_effect(self, fit, accepted, added_by_user):
        own = fit.own
        return WithEffect(
            effect=fit.effect, strength=fit.strength, ci95=fit.ci95, error=own.figures["error"],
            chi2_per_dof=own.figures["chi2_per_dof"], rss_m2=own.figures["rss_m2"],
            heldout_error=fit.heldout_error, heldout_chi2_per_dof=own.heldout_figures["chi2_per_dof"],
            parameters={fit.effect: fit.strength}, accepted=accepted, added_by_user=added_by_user,
            localise=localise(self.trials, self.fit_k, own.fit.programmes, self.sigma),
            extra={"excess_rms_mm": own.figures["excess_rms_mm"],
                   "heldout_excess_rms_mm": own.heldout_figures["excess_rms_mm"]})

    def curves(self, fit):
        def both(fit_programmes, held_programmes):
            return (curves(self.trials, self.fit_k, fit_programmes, self.held_k)
                    + curves(self.trials, self.held_k, held_programmes, self.held_k))

        out = {"baseline": both(self.base_fit, self.base_held)}
        if fit is not None:
            out["with_effect"] = both(fit.own.fit.programmes, fit.own.held)
        return out

    def reference_note(self) -> dict:
        """What the findings are relative to, and how far that model is from these data."""
        b = self.baseline
        far = (f"it leaves chi^2/dof {b['chi2_per_dof']:.3g} on the fitting reaches and "
               f"{b.get('heldout_chi2_per_dof', float('nan')):.3g} on the held-out ones "
               f"({b['excess_rms_mm']:.3g} mm RMS beyond the marker noise)")
        if self.reference.is_paper:
            note = ("Findings are relative to the paper's uniform model (E = 1e6 Pa along the whole "
                    f"trunk, drag 2 /s), as measured against these data: {far}. A stiffness profile "
                    "of the animal, or of a trunk that is not our truss, shows as a missing gradient; "
                    "for findings relative to reference backbones, calibrate on them "
                    "(trunklab calibrate elephant) and diagnose with --baseline.")
        else:
            note = (f"Findings are relative to the baseline calibrated on {self.reference.source} "
                    f"(--baseline): {far}.")
        return {"kind": "paper_uniform" if self.reference.is_paper else "calibrated",
                "source": self.reference.source, "parameters": self.reference.describe(),
                "chi2_per_dof": b["chi2_per_dof"], "heldout_chi2_per_dof": b.get("heldout_chi2_per_dof"),
                "note": note}

    def report_keys(self):
        return {"baseline_reference": self.reference_note(),
                "force_model": "reaching synergy: eleven numbers per trial, fitted by forward simulation "
                               "(trunklab.datagen.elephant.synergy)",
                "n_simulations": int(RUNS["reaches"] - self.runs_before),
                "crossvalidation": self.crossvalidation}
