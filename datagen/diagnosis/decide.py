"""The held-out decision: does a candidate effect explain the misfit?

An effect counts only if all of these hold (REFERENCE.md, "A diagnosis loop that holds
up"), judged on held-out units (whole force levels or trials that took no part in the fit):

- **material**: the refit removes at least ``EXCESS_FRACTION`` of the held-out misfit that
  noise does not explain, RSS_base - RSS_with >= f (RSS_base - n sigma^2), or what it
  leaves is within noise, RSS_with / sigma^2 - n <= ``NOISE_SD_MULTIPLE`` sqrt(2 n) (two
  standard deviations of a chi^2 with n degrees of freedom), and
- **significant out of sample**: that reduction is large against the noise,
  (RSS_base - RSS_with) / sigma^2 >= ``MIN_HELDOUT_CHI2_DROP`` (a 5-sigma likelihood-ratio
  gain on data the fit never saw; on null data it is a chi^2-sized number of order 1);
- **physical**: the fitted strength lies inside the effect's allowed range, not on 0;
- **non-zero**: its 95 % interval excludes 0.

Judging the share of the *excess* over noise (rather than the raw held-out error, which
noise floors) keeps a weak but real effect detectable at high noise, while the chi^2 drop
keeps noise from passing as a share of nothing. The share alone asks too much where the
excess is itself of the size of the chi^2's own scatter: on two held-out elephant reaches
(about 12 000 values) a planted gradient of 0.25 at 6 mm lowered the held-out chi^2 by 37
out of an excess of 160, when the scatter of that excess is 155; what the refit left was
noise, yet the share said 27 %. Hence the second way to be material. On null data the
held-out drops were -1.5 to 0, so the chi^2 drop still guards against false alarms. AICc is
reported, not decisive: on long, correlated series a small AIC gain appears with no real
effect.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# The two-sided 95 % point of the standard normal: every Wald interval of the diagnosis
# (the baseline's parameters, every candidate's strength, human and elephant) uses it.
Z95 = 1.959964
EXCESS_FRACTION = 0.5
MIN_HELDOUT_CHI2_DROP = 25.0
NOISE_SD_MULTIPLE = 2.0
RULE = {
    "excess_fraction": EXCESS_FRACTION,
    "min_heldout_chi2_drop": MIN_HELDOUT_CHI2_DROP,
    "noise_sd_multiple": NOISE_SD_MULTIPLE,
    "requires": ["removes >= excess_fraction of the held-out misfit beyond noise, or leaves a "
                 "held-out chi^2 within noise_sd_multiple * sqrt(2 n) of n",
                 "held-out chi^2 drop >= min_heldout_chi2_drop",
                 "strength inside the allowed range", "95% interval excludes 0"],
}


def interval95(value: float, sd: float) -> tuple[float, float]:
    """The Wald 95 % interval value +- Z95 sd."""
    return float(value - Z95 * sd), float(value + Z95 * sd)


@dataclass(frozen=True)
class Decision:
    accepted: bool
    heldout_reduction: float  # 1 - heldout_error_with / heldout_error_baseline
    # share of the held-out misfit beyond noise that the effect removes; None where the
    # baseline left none (the rule then floors the excess at one sample's noise)
    excess_explained: float | None
    heldout_chi2_drop: float  # (RSS_base - RSS_with) / sigma^2 on held-out units
    heldout_chi2_left: float  # RSS_with / sigma^2 - n: the held-out misfit beyond noise left
    reasons: tuple[str, ...]  # why it was rejected (empty when accepted)


def decide(
    heldout_rss_base: float,
    heldout_rss_with: float,
    n_heldout: int,
    sigma: float,
    strength: float,
    ci95: tuple[float, float],
    allowed: tuple[float, float],
) -> Decision:
    drop = heldout_rss_base - heldout_rss_with
    # Floored at one sample's noise: where the baseline's held-out misfit is already at the
    # noise (a short held-out reach), the share would be a division by nothing (it was
    # reported as 1e296); floored, it equals the chi^2 drop, so the decision is unchanged.
    excess = max(heldout_rss_base - n_heldout * sigma**2, sigma**2)
    share = drop / excess
    chi2_drop = drop / sigma**2
    reduction = 1.0 - (heldout_rss_with / heldout_rss_base) ** 0.5 if heldout_rss_base > 0 else 0.0
    left = heldout_rss_with / sigma**2 - n_heldout
    noise_band = NOISE_SD_MULTIPLE * math.sqrt(2.0 * n_heldout)
    reasons = []
    if share < EXCESS_FRACTION and left > noise_band:
        reasons.append(f"explains {max(share, 0):.0%} < {EXCESS_FRACTION:.0%} of the held-out misfit beyond "
                       f"noise and leaves {left:.0f} chi^2 beyond noise (> {noise_band:.0f})")
    if chi2_drop < MIN_HELDOUT_CHI2_DROP:
        reasons.append(f"held-out chi^2 falls by {chi2_drop:.1f} < {MIN_HELDOUT_CHI2_DROP:g}")
    reasons += estimate_reasons(strength, ci95, allowed)
    shown = float(share) if heldout_rss_base - n_heldout * sigma**2 > sigma**2 else None
    return Decision(not reasons, reduction, shown, float(chi2_drop), float(left), tuple(reasons))


@dataclass(frozen=True)
class HeldoutInformation:
    expected_chi2_drop: float  # mean held-out chi^2 drop at the fitted strength
    expected_chi2_drop_sd: float  # its standard deviation over noise draws (leading term)
    detectable_strength: float  # strength whose mean drop equals MIN_HELDOUT_CHI2_DROP


def heldout_information(strength: float, strength_sd: float, fit_size: float,
                        fold_sizes: list[float], total_size: float) -> HeldoutInformation | None:
    """The held-out chi^2 drop to expect from an effect of ``strength`` (module docstring).

    Sizes are in any additive measure of what the data say about the strength: numbers of
    values where every value says as much, or each unit's profiled information.
    ``strength_sd``: the fitted strength's standard deviation on data of ``fit_size``;
    ``fold_sizes``: the held-out folds, each judged at a strength fitted on the rest of
    ``total_size`` (one fold for a single split). None where the fit gives no finite,
    positive standard deviation or the folds carry nothing.
    """
    if not (math.isfinite(strength_sd) and strength_sd > 0 and fit_size > 0 and sum(fold_sizes) > 0):
        return None
    judged = sum(fold_sizes) / fit_size  # information judged, in units of the fit's
    penalty = sum(n / (total_size - n) for n in fold_sizes if n < total_size)
    z2 = (strength / strength_sd) ** 2
    return HeldoutInformation(
        expected_chi2_drop=float(judged * z2 - penalty),
        expected_chi2_drop_sd=float(2.0 * math.sqrt(judged * z2)),
        detectable_strength=float(strength_sd * math.sqrt((MIN_HELDOUT_CHI2_DROP + penalty) / judged)),
    )


def estimate_reasons(strength: float, ci95: tuple[float, float], allowed: tuple[float, float]) -> list[str]:
    """Why a fitted strength fails the two criteria that need no held-out data (physical,
    non-zero); empty when it passes both."""
    reasons = []
    lo, hi = allowed
    if not lo <= strength <= hi or strength == 0.0:
        reasons.append(f"strength {strength:.4g} outside the physical range ({lo}, {hi})")
    if ci95[0] <= 0.0 <= ci95[1]:
        reasons.append(f"95% interval [{ci95[0]:.3g}, {ci95[1]:.3g}] contains 0")
    return reasons
