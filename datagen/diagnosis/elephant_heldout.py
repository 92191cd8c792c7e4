"""Held-out fits of the elephant diagnosis: start points, and the decision pooled over folds.

Contract:

* :func:`grid_starts` and :func:`transferred_start` give start numbers for programme fits
  (a coarse grid over the bending bump, and optionally over where an elongating reach's
  radial muscles contract; the baseline's numbers moved as a candidate moved the fitting
  trials').
* :func:`fit_from_grid` fits every trial's programme from the grid, each elongating reach
  both with uniform and with localised radial contraction, keeping the localised fit only
  where it is better by ``LOCALISE_MARGIN_CHI2`` sigma^2.
* :func:`other_folds` splits the fitting trials into the remaining folds of the held-out
  rotation (trial k in fold k mod 4, so the primary held-out trials 4, 8, ... are one fold).
* :func:`crossvalidate` holds out each of those folds in turn for one candidate: its
  strength is refitted on the other trials (held-out trials of the primary split included),
  then the fold's programmes are refitted with that strength fixed, and the baseline's
  alongside with the same iterations (as on the primary split), each from its own earlier
  fit of those trials. It returns the held-out
  misfits of every fold, to be pooled with the primary split's; every trial is then held
  out exactly once, and no strength was fitted on a trial it is judged on.

Why: with two held-out reaches of eight, a weak tissue viscosity (0.008 s at 3 mm marker
noise) lowered the held-out chi^2 by 20, under the 25 the decision asks; held out in four
folds, all eight reaches are judged, and it fell by 107.5 (the scorecard's case, seed 110),
while a plant too weak to show (0.004 s at 6 mm, another seed) changed it by -1.2 over all
four folds. The loop runs the
folds only for a leading candidate that the primary split rejects
(:mod:`trunklab.datagen.diagnosis.elephant_loop` says why).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.diagnosis.elephant_fit import EffectProblem, ProgrammeFit, fit_programmes, fit_strengths
from trunklab.datagen.diagnosis.elephant_sim import MeasuredTrial, simulate_centres
from trunklab.datagen.elephant.synergy import Synergy

HELDOUT_EVERY = 4  # trials 4, 8, ... are held out on the primary split
# Start values of the eleven numbers, by the measured movement class (mid-range reaches).
START = {"B": Synergy(130.0, 20.0, 200.0, 0.6, 0.275, 20.0, 2.0, 130.0, 0.8),
         "BE": Synergy(130.0, 20.0, 165.0, 0.6, 0.275, 250.0, 6.0, 0.0, 0.8)}
GRID_CENTRES = (0.2, 0.35, 0.5, 0.65, 0.8)
GRID_WIDTHS = (0.2, 0.32)
# The radial grid of an elongating reach: bump centres, and sharpnesses (1 / width^2: widths
# of 0.4 and 0.25 of the trunk).
GRID_RADIAL_CENTRES = (0.25, 0.5, 0.75)
GRID_RADIAL_SHARPNESS = (6.25, 16.0)


def grid_starts(trials: list[MeasuredTrial], trunk) -> tuple[np.ndarray, np.ndarray]:
    """(uniform, localised) start numbers, under one trunk or one trunk per trial. Uniform:
    class start values with the bending bump placed by a coarse grid (one batch), radial
    contraction uniform. Localised: for reaches that elongate, the radial contraction then
    placed by a second grid around that best bend (one more batch); pure bends keep their
    uniform start."""
    trunks = list(trunk) if isinstance(trunk, (list, tuple)) else [trunk] * len(trials)
    bends = []
    for k, tr in enumerate(trials):
        base = START.get(tr.movement_class, START["BE"]).as_array()
        for c in GRID_CENTRES:
            for w in GRID_WIDTHS:
                p = base.copy()
                p[3], p[4] = c, w
                bends.append((k, p))
    uniform = _best_of_grid(trials, trunks, bends, {})
    radial = []
    for k, tr in enumerate(trials):
        for c in GRID_RADIAL_CENTRES if tr.movement_class != "B" else ():
            for sharpness in GRID_RADIAL_SHARPNESS:
                p = uniform[k][1].copy()
                p[9], p[10] = c, sharpness
                radial.append((k, p))
    elongating = {k for k, _ in radial}
    localised = _best_of_grid(trials, trunks, radial, {k: v for k, v in uniform.items() if k not in elongating})
    return (np.array([uniform[k][1] for k in range(len(trials))]),
            np.array([localised[k][1] for k in range(len(trials))]))


# How much better (in units of sigma^2, the chi^2 drop) a localised radial contraction must
# fit a reach than the uniform one to be kept: the decision's held-out margin, for two
# numbers more.
LOCALISE_MARGIN_CHI2 = 25.0


def fit_from_grid(trials: list[MeasuredTrial], trunks: list, sigma_m: float) -> ProgrammeFit:
    """Every trial's programme fitted from its grid start with uniform radial contraction
    and, for elongating reaches, also from the best localised radial start, side by side
    in one fit; per trial the localised fit only where it lowers the misfit by more than
    ``LOCALISE_MARGIN_CHI2`` sigma^2. Why both: a uniform reach stays uniform
    (elephant_fit.RADIAL_SHAPE), and peer-simulated reaches that elongate one region were
    left at chi^2 6-17 per sample by the uniform fit, against 1.3-2.8 for the pure bends of
    the same file."""
    uniform, localised = grid_starts(trials, trunks)
    elongating = [k for k, t in enumerate(trials) if t.movement_class != "B"]
    if not elongating:
        return fit_programmes(trials, trunks, uniform)
    both = fit_programmes(trials + [trials[k] for k in elongating], list(trunks) + [trunks[k] for k in elongating],
                          np.vstack([uniform, localised[elongating]]))
    pick = list(range(len(trials)))
    for i, k in enumerate(elongating):
        if both.rss[len(trials) + i] < both.rss[k] - LOCALISE_MARGIN_CHI2 * sigma_m**2:
            pick[k] = len(trials) + i
    return both.subset(pick)


def _best_of_grid(trials, trunks, rows, best: dict) -> dict:
    """Per trial (rss, numbers) of the best of ``best`` and the rows (trial, numbers), all run in one batch."""
    if not rows:
        return best
    sim = simulate_centres([trunks[k] for k, _ in rows], np.array([p for _, p in rows]),
                           np.array([trials[k].duration_s for k, _ in rows]))
    best = dict(best)
    for (k, p), c in zip(rows, sim):
        rss = float(np.sum((trials[k].centres_m - c[: trials[k].t_s.size]) ** 2))
        if k not in best or rss < best[k][0]:
            best[k] = (rss, p)
    return best


def transferred_start(trials, fit_k, held_k, base_numbers, refit_numbers) -> np.ndarray:
    """Held-out start numbers under a candidate: each held-out trial's baseline numbers plus
    the mean change (candidate refit minus baseline) over the fitting trials of its
    movement class, or over all fitting trials when none shares its class."""
    change = refit_numbers - base_numbers[fit_k]
    classes = np.array([trials[k].movement_class for k in fit_k])
    out = []
    for h in held_k:
        same = classes == trials[h].movement_class
        out.append(base_numbers[h] + (change[same] if same.any() else change).mean(axis=0))
    return np.array(out)


def other_folds(fit_k: list[int]) -> list[list[int]]:
    """The fitting trials grouped by k mod HELDOUT_EVERY: the rotation's other folds."""
    groups: dict[int, list[int]] = {}
    for k in fit_k:
        groups.setdefault(k % HELDOUT_EVERY, []).append(k)
    return [groups[g] for g in sorted(groups)]


@dataclass(frozen=True)
class Fold:
    held_k: tuple[int, ...]
    strength: float  # fitted on every other trial
    base: ProgrammeFit  # the held-out trials under the baseline
    candidate: ProgrammeFit  # the held-out trials at ``strength``


def crossvalidate(trials: list[MeasuredTrial], folds: list[list[int]], problem: EffectProblem,
                  strength: float, candidate_numbers: np.ndarray, base: ProgrammeFit,
                  base_trunk, sigma: float) -> list[Fold]:
    """Each fold held out in turn for one candidate (see the module docstring).

    ``strength`` and ``candidate_numbers`` (n_trials, 9) are the candidate's fit on the
    primary split (its fitting trials' joint refit and its held-out refits): they start each
    fold's refit, which then fits only the fold's training trials. ``base`` is the
    baseline's fit of every trial.
    """
    n, base_numbers = len(trials), base.numbers
    trains = [[k for k in range(n) if k not in held] for held in folds]
    refits = [None] * len(folds)
    # Folds with as many training trials refit side by side (one batch per iteration: at
    # 66 reaches a batch, three folds one after the other cost about twice as much).
    for size in sorted({len(t) for t in trains}):
        ids = [i for i, t in enumerate(trains) if len(t) == size]
        fits = fit_strengths([[trials[k] for k in trains[i]] for i in ids], [problem] * len(ids),
                             [strength] * len(ids), [base.subset(trains[i]) for i in ids], sigma,
                             start_numbers=[candidate_numbers[trains[i]] for i in ids], race_after=None)
        for i, fit in zip(ids, fits):
            refits[i] = (folds[i], trains[i], fit)
    # Every fold's held-out programmes in one batch: the baseline's, then the candidate's.
    # Each starts from its own converged fit of that trial (the baseline's of every trial;
    # the candidate's on the primary split, at a strength within a few per cent of the
    # fold's), not from the primary split's three points: its viscosity runs take a
    # several-fold shorter step, and from those starts the held-out fits of the folds took
    # 18 of the 40 s the folds cost (8 reaches, 0.008 s planted). A start carries no
    # strength over; only the strength's fit leaves the fold's trials out.
    held_trials = [trials[k] for held, _, _ in refits for k in held]
    trunks = [problem.trunk_at(refit.strength) for held, _, refit in refits for _ in held]
    base_held = np.concatenate([base_numbers[held] for held, _, _ in refits])
    start = np.concatenate([candidate_numbers[held] for held, _, _ in refits])
    m = len(held_trials)
    fitted = fit_programmes(held_trials * 2, [base_trunk] * m + trunks, np.vstack([base_held, start]))
    out, row = [], 0
    for held, _, refit in refits:
        rows = list(range(row, row + len(held)))
        out.append(Fold(tuple(held), refit.strength, fitted.subset(rows), fitted.subset([m + r for r in rows])))
        row += len(held)
    return out
