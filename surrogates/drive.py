"""Elephant inverse against the stereotypical linear laws, judged by the physics.

Both inverses get the same desired shapes: the final per-segment curvature and length of
held-out trials of the database. The linear laws (seed 001, Equations 12–14; fitted by
:func:`trunklab.datagen.elephant.laws.fit_stereotypical_laws` on the training split, inverted per
segment by :func:`~trunklab.datagen.elephant.laws.invert_laws`) and the surrogate each return forces;
each force set then drives the rod model on the trial's own trunk and task, and the
curvature it reaches is compared with the desired one, per segment (MAE in deg/m). The same
trials driven with their recorded forces give the floor (zero up to solver determinism).

A segment where the surrogate's MAE is below the laws' is a place where the higher-order
(nonlinear, whole-trunk) law helps; the quadratic laws of :mod:`trunklab.datagen.elephant.laws` are
the same question asked of a per-segment polynomial.
"""

from __future__ import annotations

import numpy as np

from trunklab.surrogates.data import load_split
from trunklab.surrogates.features import Columns
from trunklab.surrogates.models.elephant_forward import FORCES

CURVATURE, LENGTH = "curvature_signed_deg_per_m", "segment_length_m"  # signed: > 0 dorsal


class StereotypicalLawsBaseline:
    """The paper's laws, fitted on training rows: ``forces(columns) -> Columns``.

    ``order=1``: Eqs. 12-14 as published, inverted by one 3 x 3 solve per segment.
    ``order=2``: the quadratic laws of :func:`trunklab.datagen.elephant.laws.fit_quadratic_laws`,
    inverted by Newton iteration started from the linear laws' forces; ``converged_`` says
    where the iteration met its tolerance after the last ``forces`` call.
    """

    def __init__(self, order: int = 1):
        self.order = order

    def fit(self, train: Columns) -> "StereotypicalLawsBaseline":
        from trunklab.datagen.elephant.laws import fit_quadratic_laws, fit_stereotypical_laws

        forces = np.stack([train[name] for name in FORCES], axis=-1)  # (n, seg, [dFL, FmL, FR])
        self.laws_ = fit_stereotypical_laws(train[CURVATURE], train[LENGTH], forces)
        if self.order == 2:
            self.quadratic_ = fit_quadratic_laws(train[CURVATURE], train[LENGTH], forces)
        return self

    def forces(self, desired: Columns) -> Columns:
        from trunklab.datagen.elephant.laws import invert_laws, invert_quadratic_laws

        out = invert_laws(self.laws_, desired[CURVATURE], desired[LENGTH])
        if self.order == 2:
            out, self.converged_ = invert_quadratic_laws(
                self.quadratic_, desired[CURVATURE], desired[LENGTH], start_forces_N=out)
        return {name: out[..., k] for k, name in enumerate(FORCES)}


def _reached(physics, trials: Columns, forces: Columns) -> tuple[np.ndarray, np.ndarray]:
    columns = {**trials, **{k: np.asarray(v, dtype=float) for k, v in forces.items()}}
    out = physics.simulate(columns)
    return (np.asarray(out[CURVATURE], float).reshape(trials[CURVATURE].shape),
            np.asarray(out[LENGTH], float).reshape(trials[LENGTH].shape))


def _mae(reached: np.ndarray, desired: np.ndarray) -> list[float]:
    return [float(v) for v in np.mean(np.abs(reached - desired), axis=0)]


def _compare(physics, trials: Columns, surrogate, laws, quadratic=None) -> dict:
    """MAE per segment over the trials every force set drove to a finite shape (so all are
    judged on the same trials); the trials each set lost are counted in ``n_failed_*``."""
    desired_k, desired_l = trials[CURVATURE], trials[LENGTH]
    sets = {
        "surrogate": surrogate.predict(trials),
        "linear_laws": laws.forces(trials),
        "database_forces": {name: trials[name] for name in FORCES},
    }
    if quadratic is not None:
        sets["quadratic_laws"] = quadratic.forces(trials)
    reached = {label: _reached(physics, trials, forces) for label, forces in sets.items()}
    common = np.ones(len(desired_k), dtype=bool)
    for k, length in reached.values():
        common &= np.isfinite(k).all(axis=1) & np.isfinite(length).all(axis=1)
    result: dict = {"n_trials_driven": int(len(desired_k)), "n_trials_compared": int(common.sum())}
    for label, (k, length) in reached.items():
        result[f"curvature_mae_{label}"] = _mae(k[common], desired_k[common])
        result[f"length_mae_{label}"] = _mae(length[common], desired_l[common])
        result[f"n_failed_{label}"] = int((~np.isfinite(k).all(axis=1)).sum())
    if quadratic is not None:
        result["quadratic_laws_converged_fraction"] = float(np.mean(quadratic.converged_))
    laws_mae = np.asarray(result["curvature_mae_linear_laws"])
    for label in ("surrogate", "quadratic_laws"):
        if f"curvature_mae_{label}" not in result:
            continue
        mae = np.asarray(result[f"curvature_mae_{label}"])
        key = "higher_order_helps" if label == "surrogate" else "quadratic_laws_help"
        result[key] = {
            "segments_better": [int(i + 1) for i in np.flatnonzero(mae < laws_mae)],
            "at_or_below_laws_every_segment": bool(np.all(mae <= laws_mae)),
            "mae_ratio_per_segment": [float(v) for v in mae / np.maximum(laws_mae, 1e-12)],
        }
    return result


def _one_direction(columns: Columns) -> np.ndarray:
    """Trials that bend every segment the same way (ΔF_L ≥ 0 throughout), as in the paper."""
    return np.all(columns[FORCES[0]] >= 0.0, axis=1)


def compare_with_linear_laws(db, surrogate, fractions, truth: Columns, physics,
                             linear_laws=None, max_trials: int = 256) -> dict:
    """Per-segment curvature (and length) MAE reached by each force set on held-out trials.

    The curvature is the signed in-plane one, so Eq. 12 is linear through zero whichever way
    a trial bends and the laws are fitted on every training trial. The quadratic laws
    (``quadratic_laws``, fitted on the same trials) answer whether a higher-order law helps
    without a network. ``one_direction`` repeats the comparison in the paper's setting:
    laws fitted, and all inverses judged, on the trials with ΔF_L ≥ 0 in every segment only;
    the surrogate is the same network.
    """
    trials = {k: v[:max_trials] for k, v in truth.items()}
    train = quadratic = None
    if linear_laws is None:
        _, _, train = load_split(db, surrogate.spec, "train", fractions)
        linear_laws = StereotypicalLawsBaseline().fit(train)
        quadratic = StereotypicalLawsBaseline(order=2).fit(train)
    result = _compare(physics, trials, surrogate, linear_laws, quadratic)
    if train is not None:
        keep_train, keep_test = _one_direction(train), _one_direction(truth)
        if keep_train.sum() >= 20 and keep_test.any():
            one_way = {k: v[keep_train] for k, v in train.items()}
            subset = {k: v[keep_test][:max_trials] for k, v in truth.items()}
            result["one_direction"] = {
                "n_train_trials": int(keep_train.sum()),
                **_compare(physics, subset, surrogate, StereotypicalLawsBaseline().fit(one_way),
                           StereotypicalLawsBaseline(order=2).fit(one_way))}
    return result
