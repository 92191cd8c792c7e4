"""Read an ``.rrd`` file back into plain Python: entity path → static values and rows.

Contract: ``read_rrd(path) -> dict[str, EntityData]``. For every entity, ``static`` maps each
statically logged column (``"SeriesLines:names"``, an ``AnyValues`` field, ...) to its last
value, and ``rows`` maps each temporal column (components such as ``"Scalars:scalars"`` and
timelines such as ``"t"``) to a list, row-aligned and ordered along the first timeline.
``scalar_values(entity)`` returns a ``Scalars`` series as a float array. It uses only
``rerun.chunk`` and pyarrow (no query engine); tests and ``trunklab view --summary`` use it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError

_ROW_ID = "rerun.controls.RowId"
_TIMELINES = ("t", "sample_id", "epoch", "step", "log_time")


@dataclass
class EntityData:
    static: dict[str, object] = field(default_factory=dict)
    rows: dict[str, list] = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        return len(next(iter(self.rows.values()))) if self.rows else 0

    def components(self) -> list[str]:
        return sorted({*self.static, *(c for c in self.rows if c not in _TIMELINES)})


def read_rrd(path: Path | str) -> dict[str, EntityData]:
    """Every entity in ``path`` (see the module docstring)."""
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        raise InputError(f"no such recording: {path}")
    try:
        chunks = list(RrdReader(str(path)).stream().to_chunks())
    except Exception as exc:  # a truncated or foreign file is bad input, not a crash
        raise InputError(f"{path} is not a readable .rrd recording: {exc}") from None
    entities: dict[str, EntityData] = {}
    for chunk in chunks:
        columns = chunk.to_record_batch().to_pydict()
        columns.pop(_ROW_ID, None)
        data = entities.setdefault(chunk.entity_path, EntityData())
        if chunk.is_static:
            for name, values in columns.items():
                if values:
                    data.static[name] = values[-1]
            continue
        before = data.n_rows
        for name in set(data.rows) | set(columns):
            # Pad columns a chunk lacks with None so every list stays row-aligned.
            data.rows.setdefault(name, [None] * before).extend(columns.get(name, [None] * chunk.num_rows))
    for data in entities.values():
        data.rows = _sorted_by_time(data.rows)
    return entities


def _sorted_by_time(rows: dict[str, list]) -> dict[str, list]:
    timeline = next((name for name in _TIMELINES if name in rows), None)
    if timeline is None or any(value is None for value in rows[timeline]):
        return rows
    order = sorted(range(len(rows[timeline])), key=rows[timeline].__getitem__)
    return {name: [values[i] for i in order] for name, values in rows.items()}


def scalar_values(entity: EntityData) -> np.ndarray:
    """The ``Scalars`` series of an entity, shape (n,) or (n, k) for multi-series rows."""
    values = np.array(entity.rows.get("Scalars:scalars", []), dtype=float)
    return values[:, 0] if values.ndim == 2 and values.shape[1] == 1 else values


def summarize_rrd(path: Path | str) -> list[str]:
    """One line per entity: path, row count and component names (for humans)."""
    return [
        f"{entity}  rows={data.n_rows}  {', '.join(data.components())}"
        for entity, data in sorted(read_rrd(path).items())
    ]
