"""``run(quick) -> dict``: the human-forward surrogate against the FE physics, side by side.

The bench makes its own small database with the shipped ``quickstart`` sweep (16 subjects
around P1, three step forces), trains a human-forward surrogate on it, then times, in one
process and in alternation (:mod:`trunklab.surrogates.timing`):

- the physics: the sweep adapter rerunning the rows (beam FE, modal Newmark, identification),
  batched as the sweep batches them, seconds per row;
- the surrogate on the same rows, and on a batch of 1 and of ``large_batch`` rows (the
  same rows tiled: a network's cost does not depend on the values), seconds per row.

``surrogate_vs_physics.speedup`` is the batched figure (physics per row over surrogate per row
at ``large_batch``). The accuracy beside it is the held-out error of the bench's own small
surrogate (a floor for what a real sweep gives, not the target figures; those come from
``trunklab surrogate eval`` on ``human_population``), and how exactly the rerun physics
reproduces the stored rows.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from trunklab.surrogates.timing import time_surrogate_call, time_against_physics


def _tile(columns: dict, n: int) -> dict:
    reps = -(-n // len(columns["sample_id"]))
    return {k: np.concatenate([v] * reps)[:n] for k, v in columns.items()}


def run(quick: bool = False) -> dict:
    import trunklab.sweeps
    from trunklab.surrogates.checkpoint import load_surrogate
    from trunklab.surrogates.data import SampleSplit, load_split
    from trunklab.surrogates.database import open_database
    from trunklab.surrogates.physics import SweepPhysics
    from trunklab.surrogates.train import train_surrogate
    from trunklab.sweeps.runner import run_sweep

    large_batch = 1024
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        definition = Path(trunklab.sweeps.__file__).parent / "quickstart.toml"
        db_dir = run_sweep(definition, Path(tmp) / "db", progress=False)
        sweep_s = time.perf_counter() - started
        metrics = train_surrogate(db_dir, "human-forward", Path(tmp) / "ckpt",
                                  epochs=40 if quick else 200, progress=False)
        surrogate = load_surrogate(Path(tmp) / "ckpt")
        db = open_database(db_dir)
        physics = SweepPhysics(db)
        split = SampleSplit(**surrogate.config["split"])
        parts = [load_split(db, surrogate.spec, s, split, extra=physics.columns_needed)[2]
                 for s in ("test", "val", "train")]
        rows = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        n_rows = 12 if quick else len(rows["sample_id"])
        rows = {k: v[:n_rows] for k, v in rows.items()}
        same = time_against_physics(surrogate, physics, rows, repeats=1 if quick else 3,
                                    output_names=(*db.outputs, *db.series))
        per_row_batch1 = time_surrogate_call(surrogate, {k: v[:1] for k, v in rows.items()})
        per_row_large = time_surrogate_call(surrogate, _tile(rows, large_batch)) / large_batch
    physics_per_row = same["physics_s_per_row"]
    heldout = metrics["heldout"]
    return {
        "surrogate_vs_physics": {
            "speedup": physics_per_row / per_row_large,
            "accuracy": {
                "heldout_t8_series_rel_l2": heldout["t8_series_rel_l2"],
                "heldout_d0_rel": heldout["d0_rel"],
                "heldout_wn_rel": heldout["wn_rel"],
                "physics_reproduces_database_max_rel": max(same["physics_reproduces_database"].values()),
            },
            "speedup_same_batch": same["speedup"],
            "speedup_batch1": physics_per_row / per_row_batch1,
            "physics_s_per_row": physics_per_row,
            "surrogate_s_per_row_same_batch": same["surrogate_s_per_row"],
            "surrogate_s_per_row_batch1": per_row_batch1,
            "surrogate_s_per_row_large_batch": per_row_large,
            "large_batch": large_batch,
            "same_batch_rows": same["batch_rows"],
            "repeats": same["repeats"],
            "surrogate_threads": 1,
            "database": "quickstart (16 subjects x 3 forces)",
            "sweep_seconds": sweep_s,
            "train_epochs_run": metrics["epochs_run"],
        }
    }
