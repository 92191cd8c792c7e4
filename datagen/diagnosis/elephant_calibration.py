"""``trunklab calibrate elephant``: the baseline trunk's global parameters fitted to reference backbones.

Contract: :func:`calibrate_elephant(backbone, source)` returns the JSON dict that
:func:`trunklab.datagen.diagnosis.elephant_baseline.load_baseline` reads back
(``trunklab diagnose elephant --baseline CAL``): the calibrated
:class:`~trunklab.datagen.diagnosis.elephant_baseline.ElephantBaseline`, the parameters'
standard deviations, and how the paper's uniform model and the calibrated one fit the
fitting reaches and the held-out ones.

What is fitted: log Young's modulus at the arc fractions 0, 0.5 and 1 (log-linear between:
the global modulus and its profile along the trunk) and log of the mass-proportional drag,
shared by the fitting reaches (the diagnosis's split: every fourth reach held out), jointly
with every fitting reach's eleven synergy numbers (forces are never measured), by
Levenberg-Marquardt on the arrowhead normal equations (the four globals by their Schur
complement, then each reach's numbers given them), one batch of rod-model runs per
iteration. The held-out reaches' programmes are then fitted under the calibrated trunk and
under the paper's, side by side, which is the calibration's test. The mass scale stays 1:
with unknown forces only E / m is identified
(:mod:`~trunklab.datagen.diagnosis.elephant_baseline`).

Why calibrate at all: a stiffness profile along the trunk is a property of the animal (and
of the model standing for it). From one file it cannot be told apart from a "missing"
gradient; fitted once on reference backbones, it lets the diagnosis of a new file ask what
changed relative to the reference.
"""

from __future__ import annotations

import os

import numpy as np

from trunklab.datagen.diagnosis.elephant_baseline import ElephantBaseline, baseline_json
from trunklab.datagen.diagnosis.elephant_bounds import calibration_bound_warnings, programme_bound_warnings
from trunklab.datagen.diagnosis.elephant_fit import ProgrammeFit, linearise
from trunklab.datagen.diagnosis.elephant_heldout import fit_from_grid
from trunklab.datagen.diagnosis.elephant_sim import RUNS, parallel_reaches
from trunklab.datagen.diagnosis.threads import single_thread_blas
from trunklab.datagen.elephant.synergy import SYNERGY_LOWER, SYNERGY_UPPER
from trunklab.datagen.progress import progress_bar

PARAMETERS = ("log_youngs_modulus_base", "log_youngs_modulus_middle", "log_youngs_modulus_tip", "log_drag")
FD_STEP = 0.02  # in log units: a 2 % change of a modulus or of the drag
LOWER = np.log([1e5, 1e5, 1e5, 0.05])
UPPER = np.log([1e7, 1e7, 1e7, 50.0])
DAMPINGS = (1.0, 10.0, 100.0)  # proposals per iteration, times the current damping


def _baseline(p: np.ndarray, source: str) -> ElephantBaseline:
    return ElephantBaseline(tuple(float(v) for v in np.exp(p[:3])), float(np.exp(p[3])), 1.0, source)


def _params(b: ElephantBaseline) -> np.ndarray:
    return np.log([*b.youngs_modulus_knots_Pa, b.drag_per_s])


def _linearise(trials, p, numbers, source):
    """(residuals, numbers' Jacobians, globals' columns (n, P) per reach) at (p, numbers):
    one batch, the point once per global (the shifted run needs its partner in its group)."""
    n, P = len(trials), p.size
    trunk = _baseline(p, source).trunk()
    shifted = []
    for j in range(P):
        h = FD_STEP if p[j] + FD_STEP <= UPPER[j] else -FD_STEP
        q = p.copy()
        q[j] += h
        shifted += [(_baseline(q, source).trunk(), h)] * n
    flags = [True] * n + [False] * (n * (P - 1))
    _, res, jac, cols = linearise(trials * P, [trunk] * (n * P), np.tile(numbers, (P, 1)), shifted, flags)
    columns = [np.stack([cols[j * n + k] for j in range(P)], axis=1) for k in range(n)]
    return res[:n], jac[:n], columns


def _proposal(res, jac, columns, p, numbers, lam):
    """The damped joint Gauss-Newton step: globals by their Schur complement, then each
    reach's numbers given the globals' step."""
    P = p.size
    S, g, pieces = np.zeros((P, P)), np.zeros(P), []
    for J, C, r in zip(jac, columns, res):
        A = J.T @ J
        A = A + lam * np.diag(np.diag(A) + 1e-12)
        a_r = np.linalg.lstsq(A, J.T @ r, rcond=1e-12)[0]
        a_c = np.linalg.lstsq(A, J.T @ C, rcond=1e-12)[0]
        S += C.T @ C - (C.T @ J) @ a_c
        g += C.T @ r - (C.T @ J) @ a_r
        pieces.append((a_r, a_c))
    dp = np.linalg.lstsq(S + lam * np.diag(np.diag(S) + 1e-12), g, rcond=1e-12)[0]
    new_p = np.clip(p + np.nan_to_num(dp), LOWER, UPPER)
    x = np.array([numbers[k] + np.nan_to_num(a_r - a_c @ (new_p - p)) for k, (a_r, a_c) in enumerate(pieces)])
    return new_p, np.clip(x, SYNERGY_LOWER, SYNERGY_UPPER), S


def _rss(trials, p, numbers, source) -> float:
    trunk = _baseline(p, source).trunk()
    _, res, _, _ = linearise(trials, [trunk] * len(trials), numbers, numbers_jacobian=False)
    value = float(sum(r @ r for r in res))
    return value if np.isfinite(value) else np.inf


def _figures(trials, fit, sigma, n_params) -> dict:
    from trunklab.datagen.diagnosis.metrics import chi2_per_dof, relative_rms

    resid = np.concatenate(fit.residual)
    data = np.concatenate([t.centres_m.ravel() for t in trials])
    return {"error": relative_rms(resid, data), "chi2_per_dof": chi2_per_dof(resid, sigma, n_params),
            "units": [t.name for t in trials]}


def calibrate_elephant(backbone, source: str = "reference", progress: bool = True,
                       max_iter: int = 8, rtol: float = 1e-4, workers: int | None = None) -> dict:
    """The calibration report (module docstring); ``source`` names the reference file."""
    from trunklab.datagen.diagnosis.elephant_loop import measured_trials, noise_sd, split

    trials = measured_trials(backbone)
    fit_k, held_k = split(trials)
    sigma = noise_sd(trials)
    fit_trials, held_trials = [trials[k] for k in fit_k], [trials[k] for k in held_k]
    paper = ElephantBaseline()
    runs_before = RUNS["reaches"]
    bar = progress_bar(total=max_iter + 2, desc="calibrate elephant", enabled=progress, leave=False)
    workers = workers if workers else min(2, os.cpu_count() or 1)
    with single_thread_blas(), parallel_reaches(workers):
        paper_trunk = paper.trunk()
        paper_fit = fit_from_grid(fit_trials, [paper_trunk] * len(fit_trials), sigma)
        bar.update(1)
        p, x = _params(paper), paper_fit.numbers.copy()
        p_rss = paper_fit.total_rss
        res, jac, cols = _linearise(fit_trials, p, x, source)
        lam, iterations = 1e-2, 0
        for iterations in range(1, max_iter + 1):
            bar.update(1)
            proposals = [_proposal(res, jac, cols, p, x, lam * f) for f in DAMPINGS]
            trunks, numbers = [], []
            for q, xq, _ in proposals:
                trunks += [_baseline(q, source).trunk()] * len(fit_trials)
                numbers.append(xq)
            _, r_all, _, _ = linearise(fit_trials * len(proposals), trunks, np.concatenate(numbers),
                                       numbers_jacobian=False)
            n = len(fit_trials)
            misfits = [sum(float(r @ r) for r in r_all[i * n:(i + 1) * n]) for i in range(len(proposals))]
            misfits = [m if np.isfinite(m) else np.inf for m in misfits]
            best = int(np.argmin(misfits))
            if misfits[best] < p_rss:
                gain = (p_rss - misfits[best]) / p_rss
                p, x, p_rss = proposals[best][0], proposals[best][1], misfits[best]
                lam = max(lam * DAMPINGS[best] / 10.0, 1e-6)
                res, jac, cols = _linearise(fit_trials, p, x, source)
                if gain < rtol:
                    break
            else:
                lam *= 10.0 * DAMPINGS[-1]
                if lam > 1e4:
                    break
        _, _, S = _proposal(res, jac, cols, p, x, 0.0)
        calibrated = _baseline(p, source)
        cal_trunk = calibrated.trunk()
        nh = len(held_trials)
        held = fit_from_grid(held_trials * 2, [paper_trunk] * nh + [cal_trunk] * nh, sigma)
        bar.update(1)
    bar.close()
    n_numbers = x.size
    from trunklab.datagen.elephant.synergy import SYNERGY_NAMES

    programmes = {t.name: dict(zip(SYNERGY_NAMES, map(float, xk))) for t, xk in zip(fit_trials, x)}
    fit_cal = ProgrammeFit(x, np.array([float(r @ r) for r in res]), res, jac, [None] * len(res))
    figures = {"paper": _figures(fit_trials, paper_fit, sigma, n_numbers),
               "calibrated": _figures(fit_trials, fit_cal, sigma, n_numbers + p.size)}
    held_paper, held_cal = held.subset(list(range(nh))), held.subset(list(range(nh, 2 * nh)))
    heldout = {"paper": _figures(held_trials, held_paper, sigma, n_numbers * nh),
               "calibrated": _figures(held_trials, held_cal, sigma, n_numbers * nh)}
    chi2 = max(figures["calibrated"]["chi2_per_dof"], 1.0)
    cov = sigma**2 * chi2 * np.linalg.pinv(S)
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return baseline_json(
        calibrated,
        parameters=calibrated.describe(),
        parameter_sd_log={name: float(v) for name, v in zip(PARAMETERS, sd)},
        fit=figures, heldout=heldout, noise_sd=sigma, iterations=iterations,
        n_simulations=int(RUNS["reaches"] - runs_before),
        force_programmes=programmes,
        warnings=calibration_bound_warnings(p, LOWER, UPPER, PARAMETERS) + programme_bound_warnings(programmes),
        mass_scale_note=("not fitted: with the muscle forces unknown, a trunk of mass a m moves exactly "
                         "as one of mass m with modulus E / a and forces F / a, so the backbones fix "
                         "E / m; the modulus carries it"),
        interval_note="sd of the log parameters: Gauss-Newton scaled by the calibrated fit's chi^2/dof "
                      "where it exceeds 1",
    )

