"""From a definition to concrete work: the sampled inputs and the shards.

``sample_columns`` draws the unit-cube points of the definition's sampler, couples them
through the copula, maps each swept parameter through its marginal, and lets the adapter
add defaults and derived inputs. The result depends only on the definition (and its seed),
never on how or where the sweep runs, which is what makes the data deterministic. Shards are
consecutive blocks of ``shard_size`` samples; each row is one (sample, condition).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.sweeps.adapters import Adapter
from trunklab.sweeps.correlation import correlation_matrix, couple
from trunklab.sweeps.definition import Definition
from trunklab.sweeps.distributions import Fixed
from trunklab.sweeps.samplers import unit_samples

_U_EPS = 1e-12  # keep inverse CDFs finite at a point that lands exactly on 0 or 1


@dataclass(frozen=True)
class ShardTask:
    """Everything a worker needs for one shard; picklable, self-contained."""

    index: int
    definition: Definition
    adapter: Adapter
    samples: tuple[dict, ...]
    conditions: tuple[dict, ...]


def unit_points(definition: Definition, first: int | None = None) -> np.ndarray:
    swept = definition.swept
    u = unit_samples(definition.sampler, definition.n_samples, len(swept), definition.seed, first)
    u = np.clip(u, _U_EPS, 1.0 - _U_EPS)
    return couple(u, correlation_matrix(swept, list(definition.correlations)))


def sample_columns(definition: Definition, adapter: Adapter, first: int | None = None
                   ) -> dict[str, np.ndarray]:
    """Input columns of every sample (length n_points), ``sample_id`` first; with ``first``,
    of the first samples only (the same values as in the whole sweep)."""
    u = unit_points(definition, first)
    n = u.shape[0]
    columns: dict[str, np.ndarray] = {"sample_id": np.arange(n, dtype=np.int64)}
    swept = definition.swept
    for name, dist in definition.parameters:
        if isinstance(dist, Fixed):
            columns[name] = np.full(n, dist.value)
        else:
            values = dist.ppf(u[:, swept.index(name)])
            columns[name] = values if values.dtype == object else values.astype(np.float64)
    for name, strength in definition.effects:
        columns[f"effect_{name}"] = np.full(n, strength)
    return adapter.resolve_inputs(definition, columns)


def shard_tasks(definition: Definition, adapter: Adapter) -> list[ShardTask]:
    columns = sample_columns(definition, adapter)
    n = len(columns["sample_id"])
    conditions = tuple(adapter.conditions(definition))
    names = list(columns)
    tasks = []
    for index, start in enumerate(range(0, n, definition.shard_size)):
        stop = min(n, start + definition.shard_size)
        samples = tuple(
            {k: (int(columns[k][i]) if k == "sample_id" else _plain(columns[k][i])) for k in names}
            for i in range(start, stop)
        )
        tasks.append(ShardTask(index, definition, adapter, samples, conditions))
    return tasks


def _plain(value):
    if isinstance(value, str):
        return value
    array = np.asarray(value)
    return float(array) if array.ndim == 0 else tuple(float(v) for v in array)


def rows_per_shard(tasks: list[ShardTask]) -> dict[int, int]:
    return {t.index: len(t.samples) * len(t.conditions) for t in tasks}
