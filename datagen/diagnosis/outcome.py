"""The typed results of a diagnosis and their report.json form.

Contract: :class:`CandidateOutcome` is one entry of report.json's ``ranking`` and
:class:`WithEffect` its ``with_effect``; ``to_json()`` gives the dict the report writer
takes, the keys both families share first, then the family's own (``extra``). The meaning
of every key is docs/diagnosis.md's; :func:`rank_key` is the one sort rule of the ranking.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from trunklab.datagen.diagnosis.decide import Decision, HeldoutInformation


@dataclass(frozen=True)
class HeldoutFigures:
    """What the held-out units could show of a candidate
    (:func:`~trunklab.datagen.diagnosis.decide.heldout_information`): the chi^2 drop to expect
    on the design it was judged on, its sd, and the smallest strength a drop of the rule's
    size needs (None where the fit gives no finite standard deviation)."""

    expected_chi2_drop: float | None = None
    expected_chi2_drop_sd: float | None = None
    detectable_strength: float | None = None

    @classmethod
    def from_information(cls, judged: HeldoutInformation | None,
                         limit: HeldoutInformation | None) -> "HeldoutFigures":
        """``judged``: on the held-out design the decision used; ``limit``: on the most held-out
        data the diagnosis can judge (the same for a single split)."""
        return cls(None if judged is None else judged.expected_chi2_drop,
                   None if judged is None else judged.expected_chi2_drop_sd,
                   None if limit is None else limit.detectable_strength)


@dataclass(frozen=True)
class CandidateOutcome:
    """One candidate's refit and held-out decision, as ranked."""

    effect: str
    strength: float
    ci95: tuple[float, float]
    screen_score: float  # LM score n R^2 at strength 0
    screen_strength: float  # the screen's one-step estimate
    error: float  # relative RMS, fitting units
    heldout_error: float  # relative RMS, held-out units
    delta_aicc: float  # noise known: Delta chi^2 + 2 (core.delta_aicc)
    decision: Decision
    heldout: HeldoutFigures = HeldoutFigures()
    extra: Mapping[str, object] = field(default_factory=dict)  # the family's own keys

    def to_json(self) -> dict:
        d, h = self.decision, self.heldout
        return {
            "effect": self.effect,
            "score": d.heldout_reduction,
            "screen_score_nR2": self.screen_score,
            "screen_strength": self.screen_strength,
            "strength": self.strength,
            "ci95": list(self.ci95),
            "error": self.error,
            "heldout_error": self.heldout_error,
            "delta_aicc": self.delta_aicc,
            "heldout_excess_explained": d.excess_explained,
            "heldout_chi2_drop": d.heldout_chi2_drop,
            "heldout_chi2_left": d.heldout_chi2_left,
            "expected_heldout_chi2_drop": h.expected_chi2_drop,
            "expected_heldout_chi2_drop_sd": h.expected_chi2_drop_sd,
            "detectable_strength": h.detectable_strength,
            "accepted": d.accepted,
            "rejected_because": list(d.reasons),
            **self.extra,
        }


def rank_key(outcome: CandidateOutcome) -> tuple[bool, float]:
    """Sorted descending: accepted first, then the larger dAICc gain (-delta_aicc). A refit
    whose misfit is not finite (an unstable simulation) ranks last among its kind."""
    gain = -outcome.delta_aicc
    return outcome.decision.accepted, gain if math.isfinite(gain) or gain > 0 else -math.inf


@dataclass(frozen=True)
class WithEffect:
    """The model with the reported (or user-added) effect: report.json's ``with_effect``."""

    effect: str
    strength: float
    ci95: tuple[float, float]
    error: float  # relative RMS, fitting units
    chi2_per_dof: float  # fitting units
    rss_m2: float  # fitting units
    heldout_error: float
    heldout_chi2_per_dof: float
    parameters: Mapping[str, float]
    accepted: bool
    added_by_user: bool
    localise: Mapping[str, object]  # the family's residual summaries, fitting units
    extra: Mapping[str, object] = field(default_factory=dict)  # the family's own keys

    def to_json(self) -> dict:
        return {
            "effect": self.effect,
            "strength": self.strength,
            "ci95": list(self.ci95),
            "error": self.error,
            "chi2_per_dof": self.chi2_per_dof,
            "rss_m2": self.rss_m2,
            "heldout_error": self.heldout_error,
            "heldout_chi2_per_dof": self.heldout_chi2_per_dof,
            "parameters": dict(self.parameters),
            "accepted": self.accepted,
            "added_by_user": self.added_by_user,
            "localise": self.localise,
            **self.extra,
        }
