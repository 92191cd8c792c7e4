"""Evaluate a trained surrogate on the held-out samples of a database.

``evaluate_surrogate(ckpt_dir, db_dir)`` returns (and ``trunklab surrogate eval`` writes):

- ``heldout``: a relative error per output (:mod:`trunklab.surrogates.metrics`); for human-forward
  ``t8_series_rel_l2``, ``d0_rel`` and ``wn_rel`` among them;
- ``regions``: the headline error per tercile of each input, and the weakest region;
- ``speedup_vs_physics``: the physics' time per row over the surrogate's, both on the same
  held-out rows, timed side by side (:mod:`trunklab.surrogates.timing`); for an inverse surrogate the
  physics is the forward simulation of the same rows, the least a physics-based inverse must
  run, and usually many times over;
- for elephant-inverse, ``curvature_mae_surrogate`` and ``curvature_mae_linear_laws`` per
  segment: both force sets drive the physics on the same held-out trials and the reached
  curvature is compared with the desired one (:mod:`trunklab.surrogates.drive`);
- ``plot``: a PNG of surrogate against physics, where ``plot_path`` asks for one.

The checkpoint is an input: evaluation writes nothing into it (a read-only checkpoint is
evaluated as any other), only the plot where ``plot_path`` points; the CLI writes the
result where ``--json`` points. The database is verified against its ledger and card first
(:func:`trunklab.datagen.io.ledger.verify_database`): a damaged or foreign shard is refused.

The held-out set is the checkpoint's test split, re-derived from the sample ids, so it holds
only samples the network never saw when the database is the one it was trained on
(``database.matches_checkpoint``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.surrogates.checkpoint import load_surrogate
from trunklab.surrogates.data import SampleSplit, load_split
from trunklab.surrogates.database import open_database
from trunklab.surrogates.metrics import heldout_errors, per_sample_error, region_errors
from trunklab.surrogates.models.base import check_columns

#: Held-out rows timed against the physics, per model (see ``max_physics_rows``).
TIMING_ROWS = {"human": 512, "elephant": 32}


def evaluate_surrogate(
    ckpt_dir,
    db_dir,
    physics=None,
    linear_laws=None,
    plot_path=None,
    max_physics_rows: int | None = None,
    timing_repeats: int = 5,
    keep_arrays: bool = False,
) -> dict:
    """Held-out metrics of a checkpoint on a database (see the module docstring).

    ``physics``: a backend (:mod:`trunklab.surrogates.physics`); default, the sweep that made the
    database. ``linear_laws``: the stereotypical-law baseline for elephant-inverse; default,
    the laws of :mod:`trunklab.datagen.elephant` fitted on the training split. ``max_physics_rows``: how
    many held-out rows are timed (default :data:`TIMING_ROWS` of the model: every held-out row
    up to 512 for the millisecond human FE model, 32 for the rod model, which takes a good part
    of a second per row). ``keep_arrays`` adds the
    held-out physics and surrogate outputs (numpy, not JSON) under ``arrays`` for plotting.
    """
    surrogate = load_surrogate(ckpt_dir)
    spec = surrogate.spec
    db = open_database(db_dir, verify=True)
    trained_on = surrogate.config["database"]
    if db.model != spec.model:
        raise InputError(
            f"--db {db_dir}: holds the {db.model} model, but the checkpoint is {spec.name}"
        )
    if db.schema_version != trained_on["schema_version"]:
        raise InputError(
            f"--db {db_dir}: schema_version {db.schema_version!r}, the checkpoint was trained on "
            f"{trained_on['schema_version']!r}"
        )
    check_columns(spec, db)
    fractions = SampleSplit(**surrogate.config["split"])
    if physics is None:
        from trunklab.surrogates.physics import SweepPhysics

        physics = SweepPhysics(db)
    needed = tuple(c for c in getattr(physics, "columns_needed", ()) if db.has(c))
    _, _, truth = load_split(db, spec, "test", fractions, extra=needed)
    prediction = surrogate.predict(truth)
    headline = per_sample_error(spec.outputs[0], prediction[spec.outputs[0].column],
                                truth[spec.outputs[0].column])
    result: dict = {
        "surrogate": spec.name,
        "checkpoint": str(ckpt_dir),
        "database": {
            "path": str(db.path),
            "content_sha256": db.content_sha256,
            "matches_checkpoint": db.content_sha256 == trained_on["content_sha256"],
        },
        "n_heldout": int(len(headline)),
        "heldout": heldout_errors(spec.outputs, prediction, truth),
        "regions": region_errors(spec.inputs, truth, headline),
    }

    from trunklab.surrogates.timing import time_against_physics

    rows = _first_rows(truth, max_physics_rows or TIMING_ROWS[spec.model])
    timing = time_against_physics(
        surrogate, physics, rows, repeats=timing_repeats, output_names=(*db.outputs, *db.series)
    )
    result["timing"] = timing
    result["speedup_vs_physics"] = timing["speedup"]

    if spec.name == "elephant-inverse":
        from trunklab.surrogates.drive import compare_with_linear_laws

        result.update(compare_with_linear_laws(db, surrogate, fractions, truth, physics, linear_laws))
    if spec.name == "human-inverse":
        from trunklab.surrogates.calibration_check import compare_with_calibration

        result["calibration_check"] = compare_with_calibration(surrogate)

    from trunklab.surrogates.plots import plot_against_physics

    result["plot"] = None
    if plot_path:
        plot_against_physics(spec, truth, prediction, result, Path(plot_path))
        result["plot"] = str(plot_path)
    if keep_arrays:
        result["arrays"] = {"truth": truth, "prediction": prediction}
    return result


def _first_rows(columns: dict, n: int) -> dict:
    return {k: v[:n] for k, v in columns.items()}


def jsonable(value):
    """``value`` with numpy scalars and arrays as plain Python, ``arrays`` dropped."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items() if k != "arrays"}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value
