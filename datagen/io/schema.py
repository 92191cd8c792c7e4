"""Arrow schema of a trunklab database and its key-value metadata.

A database table has four kinds of columns, declared by a :class:`TableLayout`:

- key columns: ``sample_id`` (int64, the sample's index in the sampled sequence, stable for a
  given definition and seed), ``condition_id`` (int32), ``status`` and ``reason`` (strings);
- inputs: float64 scalars or fixed-size float64 lists (parameters, commanded forces);
- outputs: float64 scalar features;
- series: fixed-size float32 lists (time series and per-segment fields).

Units go in column names (``force_N``, ``t8_displacement_mm``). The schema carries the
metadata keys ``trunklab.schema_version``, ``trunklab.model``, ``trunklab.inputs``,
``trunklab.outputs``, ``trunklab.series`` (JSON lists of column names) and
``trunklab.provenance`` (a JSON object), all documented in docs/data_format.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa

# 2: elephant databases store the signed in-plane curvature beside its norm.
SCHEMA_VERSION = "2"
KEY_COLUMNS = ("sample_id", "condition_id", "status", "reason")
STATUS_OK = "ok"
STATUS_FAILED = "failed"  # the simulation raised (solver failure, bad geometry, ...)
STATUS_UNSTABLE = "unstable"  # the simulation ran but produced NaN/inf or blew up

META_PREFIX = "trunklab."


@dataclass(frozen=True)
class TableLayout:
    """Which columns a database holds. ``*_lengths`` give fixed list sizes (0 = scalar)."""

    model: str
    labels: tuple[str, ...] = ()  # string inputs (e.g. a stiffness case name)
    inputs: dict[str, int] = field(default_factory=dict)  # name -> list length, 0 = scalar
    outputs: tuple[str, ...] = ()
    series: dict[str, int] = field(default_factory=dict)  # name -> fixed length (>0)

    def arrow_schema(self, provenance: dict | None = None) -> pa.Schema:
        fields = [
            pa.field("sample_id", pa.int64(), nullable=False),
            pa.field("condition_id", pa.int32(), nullable=False),
            pa.field("status", pa.string(), nullable=False),
            pa.field("reason", pa.string()),
        ]
        fields += [pa.field(name, pa.string()) for name in self.labels]
        for name, length in self.inputs.items():
            kind = pa.float64() if length == 0 else pa.list_(pa.float64(), length)
            fields.append(pa.field(name, kind))
        fields += [pa.field(name, pa.float64()) for name in self.outputs]
        fields += [pa.field(name, pa.list_(pa.float32(), n)) for name, n in self.series.items()]
        return pa.schema(fields, metadata=self.metadata(provenance or {}))

    def metadata(self, provenance: dict) -> dict[bytes, bytes]:
        entries = {
            "schema_version": SCHEMA_VERSION,
            "model": self.model,
            "labels": json.dumps(list(self.labels)),
            "inputs": json.dumps(list(self.inputs)),
            "outputs": json.dumps(list(self.outputs)),
            "series": json.dumps(list(self.series)),
            "provenance": json.dumps(provenance, sort_keys=True),
        }
        return {(META_PREFIX + k).encode(): v.encode() for k, v in entries.items()}


def decode_metadata(schema: pa.Schema) -> dict:
    """The ``trunklab.*`` metadata of ``schema`` with JSON values decoded."""
    raw = {k.decode(): v.decode() for k, v in (schema.metadata or {}).items()}
    out: dict = {}
    for key, value in raw.items():
        if not key.startswith(META_PREFIX):
            continue
        short = key[len(META_PREFIX) :]
        out[short] = value if short in ("schema_version", "model") else json.loads(value)
    return out


def rows_to_table(rows: list[dict], schema: pa.Schema) -> pa.Table:
    """Build a table from row dicts; missing outputs become NaN, missing series NaN lists.

    Failures are data: a failed row carries only its keys and inputs, and still gets a full
    row of the fixed schema so every reader sees the same columns.
    """
    columns = []
    for fld in schema:
        values = [row.get(fld.name) for row in rows]
        if pa.types.is_fixed_size_list(fld.type):
            n = fld.type.list_size
            dtype = np.float32 if fld.type.value_type == pa.float32() else np.float64
            dense = np.full((len(rows), n), np.nan, dtype=dtype)
            for i, v in enumerate(values):
                if v is not None:
                    dense[i] = np.asarray(v, dtype=dtype).reshape(n)
            flat = pa.array(dense.reshape(-1), type=fld.type.value_type)
            columns.append(pa.FixedSizeListArray.from_arrays(flat, n))
        elif pa.types.is_floating(fld.type):
            columns.append(pa.array([np.nan if v is None else float(v) for v in values], fld.type))
        else:
            columns.append(pa.array(values, fld.type))
    return pa.Table.from_arrays(columns, schema=schema)
