"""The dataset card: ``README.md`` and ``stats.json`` beside the data.

``stats.json`` holds ``content_sha256`` (see :func:`trunklab.datagen.io.dataset.content_sha256`),
``n_rows``, ``n_ok``, ``n_failed`` (every status other than ``ok``), the count per status,
and per-column statistics of finite values (count, min, max, mean, std; for list columns
over all elements). Statistics are accumulated shard by shard, so a card never needs the
whole database in memory. Where the database has a ledger (``ledger.jsonl``,
:mod:`trunklab.datagen.io.ledger`), :func:`write_card` rewrites it compacted first and
``stats.json`` records its ``ledger_sha256``.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa

from trunklab.datagen.io.dataset import open_dataset, table_digest
from trunklab.datagen.io.ledger import LEDGER, ledger_bytes, read_ledger
from trunklab.datagen.io.shards import read_shard, write_atomic_bytes


class _RunningStats:
    """Count, sum, sum of squares, min and max of finite values (float64 accumulation)."""

    def __init__(self) -> None:
        self.count, self.total, self.total_sq = 0, 0.0, 0.0
        self.lo, self.hi, self.n_nonfinite = math.inf, -math.inf, 0

    def add(self, values: np.ndarray) -> None:
        values = np.asarray(values, dtype=np.float64).ravel()
        finite = values[np.isfinite(values)]
        self.n_nonfinite += values.size - finite.size
        if finite.size:
            self.count += finite.size
            self.total += float(finite.sum())
            self.total_sq += float(np.square(finite).sum())
            self.lo, self.hi = min(self.lo, float(finite.min())), max(self.hi, float(finite.max()))

    def summary(self) -> dict:
        if not self.count:
            return {"count": 0, "n_nonfinite": self.n_nonfinite}
        mean = self.total / self.count
        var = max(self.total_sq / self.count - mean * mean, 0.0)
        return {"count": self.count, "n_nonfinite": self.n_nonfinite, "min": self.lo,
                "max": self.hi, "mean": mean, "std": math.sqrt(var)}


def _numeric_values(column: pa.ChunkedArray) -> np.ndarray | None:
    kind = column.type
    if pa.types.is_fixed_size_list(kind):
        return column.combine_chunks().flatten().to_numpy(zero_copy_only=False)
    if pa.types.is_floating(kind) or pa.types.is_integer(kind):
        return column.to_numpy()
    return None


def compute_stats(path: Path) -> dict:
    info = open_dataset(path)
    digest = hashlib.sha256()
    per_column: dict[str, _RunningStats] = {}
    status_counts: dict[str, int] = {}
    n_rows = 0
    for file in info.files:
        table = read_shard(file)
        digest.update(table_digest(table))
        n_rows += table.num_rows
        for status in table.column("status").to_pylist():
            status_counts[status] = status_counts.get(status, 0) + 1
        for name in table.column_names:
            values = _numeric_values(table.column(name))
            if values is not None and name not in ("sample_id", "condition_id"):
                per_column.setdefault(name, _RunningStats()).add(values)
    n_ok = status_counts.get("ok", 0)
    return {
        "content_sha256": digest.hexdigest(),
        "n_rows": n_rows,
        "n_ok": n_ok,
        "n_failed": n_rows - n_ok,
        "status_counts": dict(sorted(status_counts.items())),
        "n_shards": len(info.files),
        "columns": {name: s.summary() for name, s in per_column.items()},
    }


def _column_lines(info) -> list[str]:
    meta = info.metadata
    role = {n: "input" for n in meta.get("inputs", [])}
    role.update({n: "label" for n in meta.get("labels", [])})
    role.update({n: "output" for n in meta.get("outputs", [])})
    role.update({n: "series" for n in meta.get("series", [])})
    lines = ["| column | type | role |", "|---|---|---|"]
    for fld in info.schema:
        lines.append(f"| `{fld.name}` | {fld.type} | {role.get(fld.name, 'key')} |")
    return lines


def write_card(path: Path, title: str, description: str) -> dict:
    """Compute ``stats.json`` and write it with ``README.md``; returns the stats."""
    path = Path(path)
    ledger = read_ledger(path)
    ledger_sha256 = None
    if ledger is not None:
        compact = ledger_bytes(ledger)
        write_atomic_bytes(path / LEDGER, compact)
        ledger_sha256 = hashlib.sha256(compact).hexdigest()
    stats = compute_stats(path)
    if ledger_sha256 is not None:
        stats["ledger_sha256"] = ledger_sha256
    info = open_dataset(path)
    prov = info.metadata.get("provenance", {})
    readme = [
        f"# {title}",
        "",
        description.strip() or "A trunklab sweep database.",
        "",
        f"- model: `{info.metadata.get('model')}`; schema version {info.metadata.get('schema_version')}",
        f"- rows: {stats['n_rows']} ({stats['n_ok']} ok, {stats['n_failed']} not ok), "
        f"shards: {stats['n_shards']}",
        f"- content_sha256: `{stats['content_sha256']}`",
        f"- definition_sha256: `{prov.get('definition_sha256')}`; sampler `{prov.get('sampler')}`, "
        f"seed {prov.get('seed')}; package {prov.get('package_version')}, "
        f"commit {prov.get('git_commit')}",
        "",
        "Read it with pandas `pd.read_parquet('data')`, polars `pl.read_parquet('data/*.parquet')`",
        "or DuckDB `SELECT * FROM read_parquet('data/*.parquet')`. Rows whose `status` is not",
        "`ok` are failed or unstable simulations kept as data: their outputs are NaN and",
        "`reason` says why. The format is described in the trunklab docs (data_format.md).",
        "",
        "## Columns",
        "",
        *_column_lines(info),
        "",
    ]
    write_atomic_bytes(path / "stats.json", json.dumps(stats, indent=2).encode())
    write_atomic_bytes(path / "README.md", "\n".join(readme).encode())
    return stats
