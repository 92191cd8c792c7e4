"""The diagnosis core that the human and the elephant diagnoses share.

Contract: :func:`run_diagnosis` takes one run of a model family (a
:class:`DiagnosisFamily`: the human's least-squares adapter, the elephant's forward-simulated
reaches) and returns the report dict that :mod:`trunklab.datagen.diagnosis.report` writes
(docs/diagnosis.md's report.json, plus the plotted arrays under ``"_curves"``, which the writer
strips). The steps, in this order for both families:

1. the family fits its baseline (its own parameters and nuisances);
2. it screens every effect to refit (its candidates, and the user's ``add`` effect);
3. it refits each one jointly with its nuisances on the fitting units and refits or
   evaluates the held-out units, returning one :class:`CandidateFit` per effect;
4. here, :func:`~trunklab.datagen.diagnosis.decide.decide` judges each on the held-out units
   (the same rule for both families); the family may judge again on more data
   (``second_look``: the elephant's folds);
5. here, the candidates are ranked (:func:`rank`), the missing effect chosen
   (:func:`choose`) and the report assembled (:func:`assemble_report`).

What the family alone knows (its fits, simulations, nuisances, held-out split, ``localise``
and ``curves``, its extra report keys) stays in the family; what the report says about the
candidates is computed once, here. The typed results (:class:`CandidateOutcome`,
:class:`WithEffect`) are in :mod:`trunklab.datagen.diagnosis.outcome`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from trunklab.datagen.diagnosis.decide import RULE, Decision, decide, interval95
from trunklab.datagen.diagnosis.outcome import CandidateOutcome, HeldoutFigures, WithEffect, rank_key
from trunklab.datagen.progress import progress_bar


@dataclass(frozen=True)
class Screen:
    """The LM screen of one effect: its score n R^2 and the one-step strength estimate."""

    score: float
    strength_step: float


@dataclass(frozen=True, eq=False)
class CandidateFit:
    """One effect refitted: the figures the decision and the ranking need, whatever the
    family, and the family's own fit objects (``own``) for what only it can report."""

    effect: str
    strength: float
    strength_sd: float  # of the strength, nuisances profiled out; inf where not identifiable
    allowed: tuple[float, float]
    rss_fit: float  # fitting units, with the effect
    rss_fit_base: float  # fitting units, the baseline
    heldout_rss: float  # held-out units, with the effect
    heldout_rss_base: float  # held-out units, the baseline (refitted alongside where it is)
    n_heldout: int  # values on the held-out units
    error: float  # relative RMS on the fitting units
    heldout_error: float  # relative RMS on the held-out units
    own: object

    @property
    def ci95(self) -> tuple[float, float]:
        return interval95(self.strength, self.strength_sd)

    def decide(self, sigma: float) -> Decision:
        return decide(self.heldout_rss_base, self.heldout_rss, self.n_heldout, sigma,
                      self.strength, self.ci95, self.allowed)


def delta_aicc(rss_with: float, rss_base: float, sigma: float, added_parameters: int = 1) -> float:
    """The AIC difference with the noise known: Delta chi^2 + 2 per added parameter.

    Why the noise-known form for both families: ``sigma`` is estimated from the data
    before any fit (second differences in time), so it does not move with the misfit; the
    form with the variance estimated from each fit's RSS, n ln(RSS_with / RSS_base), counts
    the baseline's misfit as noise and so shrinks every gain the more the baseline misses
    (on a planted quadratic damping: -4 265 against -72 144 with the noise known). For one
    added strength it orders the candidates as their fitting-unit RSS does."""
    return float((rss_with - rss_base) / sigma**2 + 2.0 * added_parameters)


def rank(outcomes: list[CandidateOutcome], candidates: tuple[str, ...]) -> list[CandidateOutcome]:
    """Accepted candidates first (the held-out decision), then by dAICc on the fitting units
    (:func:`~trunklab.datagen.diagnosis.outcome.rank_key`); an effect the user added that is
    no candidate follows the candidates. Why dAICc and not the held-out figures: with only a
    few held-out units (one or two reaches or force levels), the fitting units' chi^2
    separates close rivals (a stiffness gradient against anisotropy) far better; on the
    human scorecard the planted effect still ranks first in 18 of 18 cases."""
    ordered = sorted(outcomes, key=rank_key, reverse=True)
    return [o for o in ordered if o.effect in candidates] + [o for o in ordered if o.effect not in candidates]


def choose(ranking: list[CandidateOutcome], candidates: tuple[str, ...],
           add: str | None) -> tuple[str | None, str | None]:
    """(missing effect, effect of the with_effect entry): the missing effect is the first
    accepted candidate of the ranking (None if none is); the user's ``add`` overrides it for
    the with_effect entry only."""
    accepted = [o.effect for o in ranking if o.decision.accepted and o.effect in candidates]
    missing = accepted[0] if accepted else None
    return missing, add or missing


def assemble_report(model: str, baseline: dict, ranking: list[CandidateOutcome], missing: str | None,
                    with_effect: WithEffect | None, curves: dict, family_keys: dict) -> dict:
    """The report dict (report.json's keys in their order, then the family's own keys, then
    the curves the writer plots and strips)."""
    return {
        "model": model,
        "baseline": baseline,
        "ranking": [o.to_json() for o in ranking],
        "missing_effect": missing,
        "with_effect": None if with_effect is None else with_effect.to_json(),
        "decision_rule": RULE,
        **family_keys,
        "_curves": curves,
    }


class DiagnosisFamily(Protocol):
    """One run of a model family's diagnosis: the steps :func:`run_diagnosis` calls in order.
    An object holds one file's data and the state between its steps."""

    model: str
    candidates: tuple[str, ...]  # the effects it ranks (effects.base.diagnosis_candidates)
    sigma: float  # the noise sd of one measured value, estimated from the data, SI

    def fit_baseline(self) -> None: ...

    def screen(self, names: list[str]) -> dict[str, Screen]: ...

    def refit(self, names: list[str], screens: dict[str, Screen]) -> dict[str, CandidateFit]: ...

    def second_look(self, fits: dict[str, CandidateFit],
                    decisions: dict[str, Decision]) -> dict[str, Decision]:
        """The decisions, any of them replaced by one judged on more held-out data."""

    def heldout_figures(self, fits: dict[str, CandidateFit]) -> dict[str, HeldoutFigures]: ...

    def candidate_fields(self, fit: CandidateFit) -> dict:
        """The family's own keys of a ranking entry."""

    def baseline_summary(self) -> dict: ...

    def with_effect(self, fit: CandidateFit, accepted: bool, added_by_user: bool) -> WithEffect: ...

    def curves(self, fit: CandidateFit | None) -> dict:
        """``{"baseline": [...], "with_effect": [...]}`` (the latter where ``fit`` is given)."""

    def report_keys(self) -> dict: ...


def run_diagnosis(family: DiagnosisFamily, add: str | None = None, progress: bool = True) -> dict:
    """The diagnosis of one file (module docstring); ``add`` forces the with_effect entry."""
    names = list(family.candidates) + ([add] if add is not None and add not in family.candidates else [])
    steps = progress_bar(total=3 + 2 * len(names), desc=f"diagnose {family.model}", enabled=progress,
                         leave=False)
    family.fit_baseline()
    steps.update(2)
    screens = family.screen(names)
    steps.update(len(names))
    fits = family.refit(names, screens)
    steps.update(len(names))
    decisions = family.second_look(fits, {name: fits[name].decide(family.sigma) for name in names})
    figures = family.heldout_figures(fits)
    steps.update(1)
    steps.close()
    outcomes = [CandidateOutcome(
        effect=name, strength=fits[name].strength, ci95=fits[name].ci95,
        screen_score=screens[name].score, screen_strength=screens[name].strength_step,
        error=fits[name].error, heldout_error=fits[name].heldout_error,
        delta_aicc=delta_aicc(fits[name].rss_fit, fits[name].rss_fit_base, family.sigma),
        decision=decisions[name], heldout=figures[name], extra=family.candidate_fields(fits[name]),
    ) for name in names]
    ranking = rank(outcomes, family.candidates)
    missing, chosen = choose(ranking, family.candidates, add)
    with_effect = None if chosen is None else family.with_effect(
        fits[chosen], decisions[chosen].accepted, added_by_user=add is not None)
    return assemble_report(family.model, family.baseline_summary(), ranking, missing, with_effect,
                           family.curves(None if chosen is None else fits[chosen]), family.report_keys())
