"""Elephant inverse against the stereotypical linear laws, judged by the physics.

Both inverses get the same desired shapes: the final per-segment curvature and length of
held-out trials of the database. The linear laws (seed 001, Equations 12–14; fitted by
:func:`datagen.elephant.laws.fit_stereotypical_laws` on the training split, inverted per
segment by :func:`~datagen.elephant.laws.invert_laws`) and the surrogate each return forces;
each force set then drives the rod model on the trial's own trunk and task, and the
curvature it reaches is compared with the desired one, per segment (MAE in deg/m). The same
trials driven with their recorded forces give the floor (zero up to solver determinism).

A segment where the surrogate's MAE is below the laws' is a place where the higher-order
(nonlinear, whole-trunk) law helps.
"""

from __future__ import annotations

import numpy as np

from surrogates.data import load_split
from surrogates.features import Columns
from surrogates.models.elephant_forward import FORCES

CURVATURE, LENGTH = "curvature_deg_per_m", "segment_length_m"


class StereotypicalLawsBaseline:
    """The paper's linear laws, fitted on training rows: ``forces(columns) -> Columns``."""

    def fit(self, train: Columns) -> "StereotypicalLawsBaseline":
        from datagen.elephant.laws import fit_stereotypical_laws

        forces = np.stack([train[name] for name in FORCES], axis=-1)  # (n, seg, [dFL, FmL, FR])
        self.laws_ = fit_stereotypical_laws(train[CURVATURE], train[LENGTH], forces)
        return self

    def forces(self, desired: Columns) -> Columns:
        from datagen.elephant.laws import invert_laws

        out = invert_laws(self.laws_, desired[CURVATURE], desired[LENGTH])
        return {name: out[..., k] for k, name in enumerate(FORCES)}


def _reached(physics, trials: Columns, forces: Columns) -> tuple[np.ndarray, np.ndarray]:
    columns = {**trials, **{k: np.asarray(v, dtype=float) for k, v in forces.items()}}
    out = physics.simulate(columns)
    return (np.asarray(out[CURVATURE], float).reshape(trials[CURVATURE].shape),
            np.asarray(out[LENGTH], float).reshape(trials[LENGTH].shape))


def _mae(reached: np.ndarray, desired: np.ndarray) -> list[float]:
    return [float(v) for v in np.nanmean(np.abs(reached - desired), axis=0)]


def _compare(physics, trials: Columns, surrogate, laws) -> dict:
    desired_k, desired_l = trials[CURVATURE], trials[LENGTH]
    sets = {
        "surrogate": surrogate.predict(trials),
        "linear_laws": laws.forces(trials),
        "database_forces": {name: trials[name] for name in FORCES},
    }
    result: dict = {"n_trials_driven": int(len(desired_k))}
    for label, forces in sets.items():
        k, length = _reached(physics, trials, forces)
        result[f"curvature_mae_{label}"] = _mae(k, desired_k)
        result[f"length_mae_{label}"] = _mae(length, desired_l)
        result[f"n_failed_{label}"] = int((~np.isfinite(k).all(axis=1)).sum())
    surrogate_mae = np.asarray(result["curvature_mae_surrogate"])
    laws_mae = np.asarray(result["curvature_mae_linear_laws"])
    result["higher_order_helps"] = {
        "segments_better": [int(i + 1) for i in np.flatnonzero(surrogate_mae < laws_mae)],
        "at_or_below_laws_every_segment": bool(np.all(surrogate_mae <= laws_mae)),
        "mae_ratio_per_segment": [float(v) for v in surrogate_mae / np.maximum(laws_mae, 1e-12)],
    }
    return result


def _one_direction(columns: Columns) -> np.ndarray:
    """Trials that bend every segment the same way (ΔF_L ≥ 0 throughout), as in the paper."""
    return np.all(columns[FORCES[0]] >= 0.0, axis=1)


def compare_with_linear_laws(db, surrogate, fractions, truth: Columns, physics,
                             linear_laws=None, max_trials: int = 48) -> dict:
    """Per-segment curvature (and length) MAE reached by each force set on held-out trials.

    Two comparisons. ``all trials``: the laws fitted on every training trial. ``one_direction``:
    the curvature in a database is unsigned (the norm of its components, seed 001), so over
    trials that bend both ways Eq. 12's linear K(ΔF_L) meets a V-shaped relation; the paper's
    trials bend one way. There the laws are fitted, and both inverses judged, on the trials
    with ΔF_L ≥ 0 in every segment only; the surrogate is the same network.
    """
    trials = {k: v[:max_trials] for k, v in truth.items()}
    train = None
    if linear_laws is None:
        _, _, train = load_split(db, surrogate.spec, "train", fractions)
        linear_laws = StereotypicalLawsBaseline().fit(train)
    result = _compare(physics, trials, surrogate, linear_laws)
    if train is not None:
        keep_train, keep_test = _one_direction(train), _one_direction(truth)
        if keep_train.sum() >= 20 and keep_test.any():
            laws = StereotypicalLawsBaseline().fit({k: v[keep_train] for k, v in train.items()})
            subset = {k: v[keep_test][:max_trials] for k, v in truth.items()}
            result["one_direction"] = {"n_train_trials": int(keep_train.sum()),
                                       **_compare(physics, subset, surrogate, laws)}
    return result
