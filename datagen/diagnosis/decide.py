"""The held-out decision: does a candidate effect explain the misfit?

An effect counts only if all of these hold (REFERENCE.md, "A diagnosis loop that holds
up"): its refit lowers the error on held-out trials (whole force levels or trials that took
no part in the fit) by at least ``materiality``; its fitted strength lies in the effect's
physically allowed range; and its 95 % interval excludes 0. On long, correlated series a
small AIC gain appears with no real effect, which is why AICc is reported but not decisive.
"""

from __future__ import annotations

from dataclasses import dataclass

# A held-out error must fall by at least this fraction to count as explained.
MATERIALITY = 0.2


@dataclass(frozen=True)
class Decision:
    accepted: bool
    heldout_reduction: float  # 1 - heldout_with / heldout_baseline
    reasons: tuple[str, ...]  # why it was rejected (empty when accepted)


def decide(
    heldout_baseline: float,
    heldout_with: float,
    strength: float,
    ci95: tuple[float, float],
    allowed: tuple[float, float],
    materiality: float = MATERIALITY,
) -> Decision:
    reduction = 1.0 - heldout_with / heldout_baseline if heldout_baseline > 0 else 0.0
    reasons = []
    if reduction < materiality:
        reasons.append(f"held-out error falls by {reduction:.1%} < {materiality:.0%}")
    lo, hi = allowed
    if not lo <= strength <= hi or strength == 0.0:
        reasons.append(f"strength {strength:.4g} outside the physical range ({lo}, {hi})")
    if ci95[0] <= 0.0 <= ci95[1]:
        reasons.append(f"95% interval [{ci95[0]:.3g}, {ci95[1]:.3g}] contains 0")
    return Decision(not reasons, reduction, tuple(reasons))
