"""The physics a surrogate stands in for, run again on chosen rows of its database.

Evaluation needs the physics twice: to time it against the surrogate on the same batch, and
(for the elephant inverse) to drive the rod model with predicted forces. A *physics backend*
is any object with ``simulate(columns) -> columns``: the input columns of some rows in, the
output columns of the same rows out, in the database's units.

:class:`SweepPhysics` is the backend for a database made by ``trunklab sweep run``: it finds
the sweep definition whose SHA-256 the database's provenance records (beside the database as
``definition.toml``/``sweep.toml``, or among the shipped ``sweeps/*.toml``) and calls that
model's sweep adapter, the very code that wrote the rows. Tests pass their own backend.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Protocol

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.surrogates.database import Database
from trunklab.surrogates.features import Columns


class PhysicsBackend(Protocol):
    def simulate(self, columns: Columns) -> Columns:
        """Rows' input columns → the same rows' output and series columns."""


def _candidate_definitions(db: Database) -> list[Path]:
    local = [db.path / name for name in ("definition.toml", "sweep.toml")]
    import trunklab.sweeps

    shipped = sorted(Path(trunklab.sweeps.__file__).parent.glob("**/*.toml"))
    return [p for p in (*local, *shipped) if p.is_file()]


def find_definition(db: Database) -> Path:
    """The definition file whose bytes hash to the database's ``definition_sha256``."""
    wanted = db.provenance.get("definition_sha256")
    if not wanted:
        raise InputError(f"--db {db.path}: provenance has no definition_sha256; cannot rerun the physics")
    for path in _candidate_definitions(db):
        if hashlib.sha256(path.read_bytes()).hexdigest() == wanted:
            return path
    name = db.provenance.get("definition_name", "?")
    raise InputError(
        f"--db {db.path}: the sweep definition {name!r} (sha256 {wanted[:12]}) is not beside the "
        f"database nor among the shipped sweeps; cannot rerun the physics"
    )


class SweepPhysics:
    """Rerun rows through the sweep adapter of the definition that made the database."""

    def __init__(self, db: Database):
        from trunklab.sweeps.adapters import get_adapter
        from trunklab.sweeps.definition import load_definition

        self.db = db
        self.adapter = get_adapter(db.model)
        self.definition = load_definition(find_definition(db), self.adapter)
        self.conditions = tuple(self.adapter.conditions(self.definition))
        condition_columns = {k for c in self.conditions for k in c}
        # Sampled inputs are the declared inputs the conditions do not set.
        self.sample_inputs = [n for n in db.inputs if n not in condition_columns]

    @property
    def columns_needed(self) -> tuple[str, ...]:
        """Database columns :meth:`simulate` reads: the keys and the sampled inputs."""
        return ("sample_id", "condition_id", *self.sample_inputs)

    def simulate(self, columns: Columns) -> Columns:
        """Rerun the given rows as the sweep ran them.

        Rows of one sample that share its inputs run together under their conditions, and
        samples that run under the same conditions go to the adapter in one call, with BLAS on
        one thread: exactly the batching and threading of a sweep worker, so the physics is
        timed as it is really run. A sample whose
        rows differ (forces predicted per row) runs each row under its own condition.
        ``rows_computed`` says how many (sample, condition) pairs the adapter computed.
        """
        sample_ids = np.asarray(columns["sample_id"], dtype=np.int64)
        condition_ids = np.asarray(columns["condition_id"], dtype=np.int64)
        samples = [self._sample(columns, i) for i in range(len(sample_ids))]
        calls: dict[tuple[int, ...], list[tuple[dict, list[int]]]] = {}
        for sid in dict.fromkeys(sample_ids.tolist()):
            rows = np.flatnonzero(sample_ids == sid).tolist()
            if all(samples[r] == samples[rows[0]] for r in rows):
                cids = tuple(int(condition_ids[r]) for r in rows)
                calls.setdefault(cids, []).append((samples[rows[0]], rows))
            else:
                for r in rows:
                    calls.setdefault((int(condition_ids[r]),), []).append((samples[r], [r]))
        results: list[dict | None] = [None] * len(samples)
        self.rows_computed = 0
        from trunklab.sweeps.execution import single_threaded_blas

        for cids, members in calls.items():
            conditions = [dict(self.conditions[c]) for c in cids]
            with single_threaded_blas():
                out = self.adapter.run_shard(self.definition, [m for m, _ in members], conditions)
            self.rows_computed += len(out)
            by_key = {(int(row["sample_id"]), int(row["condition_id"])): row for row in out}
            for sample, rows in members:
                for k, r in enumerate(rows):
                    results[r] = by_key[(sample["sample_id"], k)]
        keys = {key for row in results for key in row}
        return {key: _stack([row.get(key) for row in results]) for key in keys}

    def _sample(self, columns: Columns, i: int) -> dict:
        sample = {"sample_id": int(columns["sample_id"][i])}
        for name in self.sample_inputs:
            value = np.asarray(columns[name][i], dtype=np.float64)
            sample[name] = float(value) if value.ndim == 0 else tuple(value.tolist())
        return sample


def _stack(values: list) -> np.ndarray:
    """Row values → one array; a failed row's missing value becomes NaN of the right width."""
    present = [v for v in values if v is not None]
    if present and isinstance(present[0], str):
        return np.asarray(values, dtype=object)
    width = np.asarray(present[0]).size if present else 1
    out = np.full((len(values), width), np.nan)
    for i, v in enumerate(values):
        if v is not None:
            out[i] = np.asarray(v, dtype=np.float64).reshape(width)
    return out[:, 0] if width == 1 and np.asarray(present[0] if present else 0.0).ndim == 0 else out
