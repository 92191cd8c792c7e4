"""Diagnosis of a human summary table (seed 000's Table 2): one linear model per subject.

A linear trunk has one step response per newton: its identified overshoot per newton
d0/F, damped frequency f_d and damping ratio zeta do not depend on the force level. So the
test of linearity on a Table-2-like file is: fit one linear parameter set per subject to all
its usable rows, and look at the trends of the residuals with force. Each candidate effect
is then refitted jointly with the linear parameters. Model rows are identified exactly as
the experiment identifies its responses (``trunklab.datagen.human.identify_response`` on the
model's step response to the table's force), so like is compared with like.

Rows whose measured quantities contradict each other (``RowCheck.usable``) are flagged and
not fitted. Observation noise (an assumption, stated in the report): 3 % on d0/F and f_d,
0.02 on zeta; a few times the table's printed precision. With two or three usable rows per
subject (6-9 numbers for 3-4 parameters) there is nothing to hold out: the table result is
an in-sample comparison of chi^2, and says what the trends point to, not a decision.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.diagnosis.fitting import FitProblem
from trunklab.datagen.diagnosis.human_batch import simulate_groups
from trunklab.datagen.diagnosis.lockstep import fit_lockstep
from trunklab.datagen.diagnosis.metrics import linear_trend
from trunklab.datagen.diagnosis.threads import single_thread_blas
from trunklab.datagen.effects import make_effect
from trunklab.datagen.effects.base import diagnosis_candidates
from trunklab.datagen.measurements.human_table import load_human_table

SIGMA = np.array([0.03, 0.03, 0.02])  # log(d0/F), log(f_d), zeta
FEATURES = ("log_compliance", "log_damped_frequency", "damping_ratio")
LOWER = np.array([0.05, 0.02, 0.02])
UPPER = np.array([50.0, 5.0, 0.7])
STEP = np.array([1e-3, 1e-3, 1e-4])


def _features(t, displacement, force_max_N):
    from trunklab.datagen.human import identify_response

    f = identify_response(t, displacement, np.full_like(t, force_max_N))
    return np.array([np.log(f.d0_m / force_max_N), np.log(f.wd_Hz), f.damping_ratio])


def _observed(row) -> np.ndarray:
    return np.array([np.log(row["overshoot_d0_mm"] * 1e-3 / row["force_max_N"]),
                     np.log(row["wd_Hz"]), row["damping_ratio"]])


class _TableModel:
    def __init__(self, anthropometry, forces_N):
        from trunklab.datagen.human import step_force

        self.anthropometry = anthropometry
        self.forces_N = np.asarray(forces_N, float)
        # 1.2 s at 1 kHz holds 3-4 damped periods of a 2.7-3.8 Hz trunk, all the extrema the
        # identification uses; the table's own records were 2 kHz, which changes nothing in a
        # noise-free simulated response but costs 3x the steps.
        records = [step_force(f, duration_s=1.2, fs_hz=1000.0) for f in self.forces_N]
        self.t = records[0][0]
        self.force = np.stack([r[1] for r in records])

    def predict(self, rows, requests):
        X, classes, strengths, sizes = [], [], [], []
        for effect, base, theta in requests:
            cls = None if effect is None else type(make_effect(effect, 0.0))
            X.append(np.atleast_2d(base))
            classes += [cls] * len(X[-1])
            strengths.append(np.broadcast_to(theta, (len(X[-1]),)))
            sizes.append(len(X[-1]))
        with np.errstate(all="ignore"):
            disp = simulate_groups(self.anthropometry, np.vstack(X), classes,
                                   np.concatenate(strengths), self.force[rows], self.t[1] - self.t[0])
        out = np.array([[(_features(self.t, disp[g, k], self.forces_N[r]) / SIGMA)
                         for k, r in enumerate(rows)] for g in range(len(disp))])
        return np.split(out.reshape(len(disp), -1), np.cumsum(sizes)[:-1])


def _fit_all(model, rows, observed, candidates, x0):
    data = (observed[rows] / SIGMA).ravel()

    def problem(effect, start):
        if effect is None:
            return FitProblem(("stiffness_scale", "mass_scale", "damping_ratio"), start, LOWER,
                              UPPER, STEP, None, data, 1.0)
        cls = type(make_effect(effect, 0.0))
        return FitProblem(("stiffness_scale", "mass_scale", "damping_ratio", effect), start,
                          np.append(LOWER, cls.allowed[0]), np.append(UPPER, cls.allowed[1]),
                          np.append(STEP, 0.05 * cls.typical), None, data, 1.0)

    base = fit_lockstep([problem(None, x0)], lambda b: model.predict(rows, [(None, X, 0.0) for _, X in b]),
                        max_iterations=25, rtol=1e-8)[0]
    names = list(candidates)
    problems = [problem(n, np.append(base.x, 0.3 * make_effect(n, 0.0).typical)) for n in names]

    def predict_all(batches):
        return model.predict(rows, [(names[k], X[:, :3], X[:, 3]) for k, X in batches])

    return base, dict(zip(names, fit_lockstep(problems, predict_all, max_iterations=20, rtol=1e-8)))


def diagnose_table(path: str | Path, progress: bool = False, candidates=None) -> dict:
    """Per subject: the linear fit and each candidate's joint refit (``candidates``: every
    human diagnosis candidate by default)."""
    from trunklab.datagen.human import SUBJECTS

    frame, checks = load_human_table(path)
    candidates = list(diagnosis_candidates("human") if candidates is None else candidates)
    result = {"observation_sd": dict(zip(FEATURES, SIGMA.tolist())), "subjects": {}}
    with single_thread_blas():
        for subject in sorted(frame["subject"].unique()):
            index = [i for i in range(len(frame)) if frame.loc[i, "subject"] == subject]
            flags = [{"force_max_N": checks[i].force_max_N, "usable": checks[i].usable,
                      "failures": checks[i].failures,
                      "mass_from_damped_frequency": checks[i].mass_from_damped_frequency < 0.01}
                     for i in index]
            usable = [i for i in index if checks[i].usable]
            entry = {"rows": flags, "fitted_force_levels_N": [float(frame.loc[i, "force_max_N"]) for i in usable]}
            result["subjects"][subject] = entry
            if subject not in SUBJECTS or len(usable) < 2:
                entry["note"] = "fewer than 2 usable rows (or unknown subject): nothing to fit"
                continue
            sub = frame.loc[usable].reset_index(drop=True)
            observed = np.stack([_observed(r) for _, r in sub.iterrows()])
            model = _TableModel(SUBJECTS[subject], sub["force_max_N"].to_numpy(float))
            rows = list(range(len(sub)))
            base, refits = _fit_all(model, rows, observed, candidates, np.array([1.0, 0.5, 0.25]))
            entry.update(_summaries(sub, observed, base, refits))
    return result


def _as_quantities(observed: np.ndarray, model: np.ndarray, prefix: str = "linear_") -> dict:
    """Features (log d0/F, log f_d, zeta) as the table's quantities: the table's under their
    own names, the model's under ``prefix`` + name."""
    table = {"compliance_mm_per_N": np.exp(observed[0]) * 1e3, "wd_Hz": np.exp(observed[1]),
             "damping_ratio": observed[2]}
    fitted = {"compliance_mm_per_N": np.exp(model[0]) * 1e3, "wd_Hz": np.exp(model[1]),
              "damping_ratio": model[2]}
    return {**{k: float(v) for k, v in table.items()}, **{prefix + k: float(v) for k, v in fitted.items()}}


def _summaries(sub, observed, base, refits) -> dict:
    force = sub["force_max_N"].to_numpy(float)
    resid = base.residual.reshape(len(force), 3)  # in units of the observation sd
    trends = {name: linear_trend(force, resid[:, j] * SIGMA[j]) for j, name in enumerate(FEATURES)}
    table = {
        "linear_parameters": dict(zip(base.names, map(float, base.x))),
        "linear_chi2": float(base.rss),
        "observed_vs_linear": [{"force_max_N": float(f), **_as_quantities(o, o - r * SIGMA)}
                               for f, o, r in zip(force, observed, resid)],
        "residual_trend_vs_force": trends,
        "candidates": [],
    }
    for name, r in refits.items():
        fitted = r.residual.reshape(len(force), 3)
        table["candidates"].append({
            "effect": name, "strength": r.value(name), "ci95": list(r.ci95(name)),
            "strength_sd": float(r.stderr[r.names.index(name)]),
            "chi2": float(r.rss), "chi2_drop": float(base.rss - r.rss),
            # the model's identified quantities with the effect, beside the table's
            "rows": [{"force_max_N": float(f), **_as_quantities(o, o - q * SIGMA, prefix="model_")}
                     for f, o, q in zip(force, observed, fitted)],
        })
    table["candidates"].sort(key=lambda c: c["chi2"])
    return table


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(diagnose_table(sys.argv[1] if len(sys.argv) > 1 else
                                    "datasets/experimental/human_trunk_table2.csv"), indent=1))
