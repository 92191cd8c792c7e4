"""Surrogate against physics on the same batch of rows, timed side by side.

Both sides get the same physical input columns and return physical output columns, so the
surrogate's time includes encoding, normalisation and decoding, not only the network. Each
side is timed ``repeats`` times in alternation (physics, surrogate, physics, ...) so a
machine that slows down during the run slows both; the medians are reported. The surrogate,
being microseconds per row, is run in an inner loop long enough (≥ 0.2 s) to time reliably,
on one torch thread under ``torch.inference_mode`` (:meth:`Surrogate.predict`). The result
says what was timed: the rows, the outputs each side produced, and the threads.

The physics' own outputs are compared with the database's, which checks that the batch that
was timed is the computation that made the data.
"""

from __future__ import annotations

import time

import numpy as np

from trunklab.surrogates.checkpoint import Surrogate
from trunklab.surrogates.features import Columns


def time_surrogate_call(surrogate: Surrogate, rows: Columns, min_seconds: float = 0.2) -> float:
    import torch

    # One thread, as the physics runs in one process: intra-op threads on a small batch
    # mostly wait for each other, and on a shared machine they wait for other jobs too.
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        surrogate.predict(rows)  # warm-up: first call allocates
        loops, elapsed = 0, 0.0
        start = time.perf_counter()
        while elapsed < min_seconds:
            surrogate.predict(rows)
            loops += 1
            elapsed = time.perf_counter() - start
    finally:
        torch.set_num_threads(threads)
    return elapsed / loops


def time_against_physics(
    surrogate: Surrogate, physics, rows: Columns, repeats: int = 5, output_names=()
) -> dict:
    n = len(next(iter(rows.values())))
    physics_s, surrogate_s = [], []
    out = None
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        out = physics.simulate(rows)
        physics_s.append(time.perf_counter() - start)
        surrogate_s.append(time_surrogate_call(surrogate, rows))
    # The sweep adapter runs whole samples; when it computed more pairs than were asked for,
    # the physics' cost per row is per pair it computed.
    computed = int(getattr(physics, "rows_computed", n) or n)
    physics_per_row = float(np.median(physics_s)) / computed
    surrogate_per_row = float(np.median(surrogate_s)) / n
    physics_outputs = sorted(k for k in out if k in set(output_names)) if output_names else sorted(out)
    return {
        "what": ("physics: the sweep adapter rerunning these rows as the sweep batches them; "
                 "surrogate: predict() on the same rows, encoding and decoding included, "
                 "one torch thread"),
        "physics_outputs": physics_outputs,
        "surrogate_outputs": [b.column for b in surrogate.spec.outputs],
        "physics_outputs_not_predicted": sorted(set(physics_outputs)
                                                - {b.column for b in surrogate.spec.outputs}),
        "batch_rows": int(n),
        "physics_rows_computed": computed,
        "repeats": int(max(1, repeats)),
        "surrogate_threads": 1,
        "physics_s_per_row": physics_per_row,
        "surrogate_s_per_row": surrogate_per_row,
        "speedup": physics_per_row / surrogate_per_row,
        "physics_reproduces_database": _reproduction(rows, out, output_names),
    }


def _reproduction(rows: Columns, physics_out: Columns, output_names) -> dict:
    """Largest difference between the rerun physics and the stored rows, relative to each
    row's largest value, per physics output present in both."""
    report = {}
    for name in output_names:
        if name not in physics_out or name not in rows:
            continue
        stored = np.asarray(rows[name], dtype=float).reshape(len(rows[name]), -1)
        rerun = np.asarray(physics_out[name], dtype=float).reshape(stored.shape)
        scale = np.maximum(np.abs(stored).max(axis=1, keepdims=True), 1e-12)
        report[name] = float(np.nanmax(np.abs(rerun - stored) / scale))
    return report
