"""The human diagnosis: a :class:`~trunklab.datagen.diagnosis.adapter.DiagnosisModel` in, the
report dict of :func:`trunklab.datagen.diagnosis.core.run_diagnosis` out.

Contract: :func:`run_loop(adapter, add=None)` returns report.json's dict plus the arrays the
writer plots (``"_curves"``). This module is the human family of the core: it says how the
model is fitted, the core decides, ranks and assembles.

1. Calibrate the baseline on the fitting units; compare on those and on held-out units
   (relative RMS, chi^2/dof with the noise estimated from the data) and localise the misfit.
2. Screen every effect with the LM score of its orthogonalised sensitivity column.
3. Refit every effect jointly with the baseline parameters, in lockstep, started at the
   best strength of a coarse scan; Wald 95 % interval from the larger of the white-noise
   and the block-robust standard errors.
4. The core decides on the held-out units (:mod:`trunklab.datagen.diagnosis.decide`) and
   ranks; each entry also says what the held-out levels could show of its effect
   (:func:`trunklab.datagen.diagnosis.decide.heldout_information`, every value weighing
   alike).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.diagnosis.adapter import DiagnosisModel
from trunklab.datagen.diagnosis.core import CandidateFit, Screen, run_diagnosis
from trunklab.datagen.diagnosis.decide import heldout_information
from trunklab.datagen.diagnosis.fitting import FitProblem, FitResult, block_robust_stderr, evaluate, fit
from trunklab.datagen.diagnosis.lockstep import fit_lockstep
from trunklab.datagen.diagnosis.metrics import chi2_per_dof, relative_rms
from trunklab.datagen.diagnosis.outcome import HeldoutFigures, WithEffect
from trunklab.datagen.diagnosis.screen import ScreenScore, score_test
from trunklab.datagen.diagnosis.threads import single_thread_blas
from trunklab.datagen.effects import make_effect


# Strengths tried (in units of the effect's typical strength) to start each refit.
SCAN_MULTIPLES = np.array([0.25, 0.5, 1.0, 2.0, 4.0, 8.0])
BLOCKS_PER_UNIT = 8  # each fitted record cut into eighths for the block-robust interval


@dataclass(frozen=True, eq=False)
class HeldoutPrediction:
    residual: np.ndarray  # held-out data - prediction
    prediction: np.ndarray


@dataclass(frozen=True, eq=False)
class HumanRefit:
    """A candidate's own fit objects: the joint fit on the fitting units, and its prediction
    of the held-out units at the fitted parameters."""

    result: FitResult
    held: HeldoutPrediction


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
    strength's 95 % interval is its value +- Z95 times this."""
    i = result.names.index(name)
    return float(max(result.stderr[i], block_robust_stderr(result, blocks)[i]))


def run_loop(adapter: DiagnosisModel, add: str | None = None, progress: bool = True,
             max_steps: int | None = None) -> dict:
    """The linear stage (:mod:`trunklab.datagen.diagnosis.linear_stage`: the baseline's
    linear dynamics, the FE's or a fitted approximation's), the diagnosis against it, then
    the next missing effect with the first in the model, and so on, up to ``max_steps``
    accepted effects (:mod:`trunklab.datagen.diagnosis.stepwise`)."""
    from trunklab.datagen.diagnosis.stepwise import MAX_STEPS, stepwise

    from trunklab.datagen.diagnosis.discovery import discover
    from trunklab.datagen.diagnosis.linear_stage import choose_chain, linear_stage

    steps = MAX_STEPS if max_steps is None else max_steps

    def chain(start):
        report = run_diagnosis(HumanDiagnosis(start), add, progress)
        return stepwise(report, start, lambda step: run_diagnosis(HumanDiagnosis(step), None, progress), steps)

    with single_thread_blas():
        fe, approximation, stage = linear_stage(adapter)
        reports = [chain(fe)] + ([] if approximation is None else [chain(approximation)])
        report = choose_chain(reports, stage, fe)
        report["linear_stage"] = stage
        final, x = report.pop("_final_model")
        for other in reports:
            other.pop("_final_model", None)
        # What no candidate holds: the last model's misfit, by sparse regression over
        # physical force terms, judged on the held-out levels (None: nothing passes).
        report["discovered"] = discover(final, x)
        return report


class HumanDiagnosis:
    """The human family of :func:`trunklab.datagen.diagnosis.core.run_diagnosis`: one
    adapter's fits, held-out predictions and report fields."""

    def __init__(self, adapter: DiagnosisModel):
        self.adapter = adapter
        self.model = adapter.model
        self.candidates = tuple(adapter.candidates)
        self.sigma = adapter.sigma
        self.fit_units, self.held_units = adapter.split()
        self.classes: dict[str, type] = {}
        self.screens: dict[str, ScreenScore] = {}

    def _problem(self, units, effect: str | None, x0=None) -> FitProblem:
        a = self.adapter
        p = len(a.base_names)
        if effect is None:
            predict = lambda X: a.predict(units, X, None, np.zeros(len(X)))  # noqa: E731
            return FitProblem(a.base_names, a.base_x0 if x0 is None else x0, a.base_lower,
                              a.base_upper, a.base_step, predict, a.data(units), a.sigma)
        cls = self.classes[effect]
        lo, hi = cls.allowed
        predict = lambda X: a.predict(units, X[:, :p], effect, X[:, p])  # noqa: E731
        return FitProblem(a.base_names + (effect,), x0, np.append(a.base_lower, lo),
                          np.append(a.base_upper, min(hi, 1e6)), np.append(a.base_step, 0.05 * cls.typical),
                          predict, a.data(units), a.sigma)

    def _errors(self, result: FitResult) -> dict:
        return {"error": relative_rms(result.residual, self.adapter.data(self.fit_units)),
                "chi2_per_dof": chi2_per_dof(result.residual, self.sigma, result.k),
                "rss_m2": result.rss, "aicc": result.aicc}

    def fit_baseline(self) -> None:
        a = self.adapter
        self.base = fit(self._problem(self.fit_units, None))
        self.base_held = evaluate(self._problem(self.held_units, None), self.base.x)
        self.baseline = {
            **self._errors(self.base),
            "heldout_error": relative_rms(self.base_held.residual, a.data(self.held_units)),
            "heldout_chi2_per_dof": chi2_per_dof(self.base_held.residual, self.sigma, 0),
            "parameters": dict(zip(a.base_names, map(float, self.base.x))),
            "ci95": {n: list(self.base.ci95(n)) for n in a.base_names},
            "noise_sd": self.sigma,
            "input_preprocessing": getattr(a, "input_preprocessing", None),
            "fit_units": [a.unit_labels[i] for i in self.fit_units],
            "heldout_units": [a.unit_labels[i] for i in self.held_units],
            "localise": a.localise(self.fit_units, self.base.residual),
            "localise_heldout": a.localise(self.held_units, self.base_held.residual),
        }

    def screen(self, names):
        """Sensitivity columns at strength 0, every effect in one batched call."""
        self.classes = {name: type(make_effect(name, 0.0)) for name in names}
        fd = {name: 0.05 * cls.typical for name, cls in self.classes.items()}
        shifted = self.adapter.predict_many(
            self.fit_units, [(name, self.base.x[None, :], np.array([fd[name]])) for name in names])
        base, sigma = self.base, self.sigma
        for name, y_h in zip(names, shifted):
            column = (y_h[0] - base.prediction) / fd[name]
            self.screens[name] = score_test(name, base.residual / sigma, column / sigma,
                                            base.jacobian / sigma, self.classes[name].allowed)
        return {name: Screen(s.score, s.strength_step) for name, s in self.screens.items()}

    def _scanned_starts(self, names, screens) -> list[np.ndarray]:
        """Each refit's start: the baseline and the best strength of a coarse scan (baseline
        fixed). Why: the one-step screen estimate is linear in theta and underestimates
        saturating effects (friction)."""
        scans = []
        for name in names:
            lo, hi = self.classes[name].allowed
            typical = self.classes[name].typical
            scans.append(np.unique(np.clip(np.append(typical * SCAN_MULTIPLES, screens[name].strength_step),
                                           lo + 1e-3 * typical, min(hi, 1e6))))
        scanned = self.adapter.predict_many(
            self.fit_units, [(n, np.repeat(self.base.x[None, :], len(g), 0), g) for n, g in zip(names, scans)])
        data_fit = self.adapter.data(self.fit_units)
        starts = []
        for grid, y in zip(scans, scanned):
            rss = np.where(np.isfinite(y).all(axis=1), np.sum((y - data_fit) ** 2, axis=1), np.inf)
            starts.append(np.append(self.base.x, grid[np.argmin(rss)]))
        return starts

    def refit(self, names, screens):
        """Every effect refitted jointly with the baseline, in lockstep, then its prediction
        of the held-out units at the fitted parameters."""
        a, p = self.adapter, len(self.adapter.base_names)
        problems = [self._problem(self.fit_units, name, x0) for name, x0 in
                    zip(names, self._scanned_starts(names, screens))]

        def predict_all(batches):
            return a.predict_many(self.fit_units, [(names[k], X[:, :p], X[:, p]) for k, X in batches])

        # A relative RSS gain below 1e-4 per step is immaterial to every decision made here.
        fitted = fit_lockstep(problems, predict_all, max_iterations=15, rtol=1e-4)
        held_predictions = a.predict_many(
            self.held_units, [(name, r.x[None, :p], r.x[p:]) for name, r in zip(names, fitted)])
        held_data, fit_data = a.data(self.held_units), a.data(self.fit_units)
        blocks = time_blocks([a.data([u]).size for u in self.fit_units])
        fits = {}
        for name, result, y_held in zip(names, fitted, held_predictions):
            held = HeldoutPrediction(held_data - y_held[0], y_held[0])
            fits[name] = CandidateFit(
                effect=name, strength=result.value(name), strength_sd=robust_stderr(result, name, blocks),
                allowed=self.classes[name].allowed, rss_fit=result.rss, rss_fit_base=self.base.rss,
                heldout_rss=float(held.residual @ held.residual), heldout_rss_base=self.base_held.rss,
                n_heldout=held.residual.size, error=relative_rms(result.residual, fit_data),
                heldout_error=relative_rms(held.residual, held_data), own=HumanRefit(result, held))
        return fits

    def second_look(self, fits, decisions):
        return decisions  # the force levels held out are all the human diagnosis judges on

    def heldout_figures(self, fits):
        """Every value says as much of a strength: sizes are numbers of values."""
        n_fit, n_held = self.adapter.data(self.fit_units).size, self.adapter.data(self.held_units).size
        out = {}
        for name, f in fits.items():
            info = heldout_information(f.strength, f.strength_sd, n_fit, [n_held], n_fit + n_held)
            out[name] = HeldoutFigures.from_information(info, info)
        return out

    def candidate_fields(self, fit):
        return {"screen_r2": self.screens[fit.effect].r_squared}

    def baseline_summary(self):
        return self.baseline

    def with_effect(self, fit, accepted, added_by_user):
        result, held = fit.own.result, fit.own.held
        errors = self._errors(result)
        return WithEffect(
            effect=fit.effect, strength=fit.strength, ci95=fit.ci95, error=errors["error"],
            chi2_per_dof=errors["chi2_per_dof"], rss_m2=errors["rss_m2"], heldout_error=fit.heldout_error,
            heldout_chi2_per_dof=chi2_per_dof(held.residual, self.sigma, 0),
            parameters=dict(zip(result.names, map(float, result.x))), accepted=accepted,
            added_by_user=added_by_user, localise=self.adapter.localise(self.fit_units, result.residual),
            extra={"aicc": errors["aicc"]})

    def curves(self, fit):
        units = self.fit_units + self.held_units
        out = {"baseline": self.adapter.curves(
            units, np.concatenate([self.base.prediction, self.base_held.prediction]))}
        if fit is not None:
            out["with_effect"] = self.adapter.curves(
                units, np.concatenate([fit.own.result.prediction, fit.own.held.prediction]))
        return out

    def report_keys(self):
        return {}
