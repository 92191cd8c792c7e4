"""``run_sweep``: a definition in, a Parquet database directory out.

The runner validates everything before it writes anything (definition, derived inputs, the
output directory, the engine options), records a manifest, computes the missing shards on
the chosen engine, writes each one atomically as it arrives, and writes the dataset card
once every shard is present. ``resume=True`` recomputes only the shards that are missing or
unreadable, so a sweep killed at any point completes with every row exactly once.
"""

from __future__ import annotations

import os
from pathlib import Path

from trunklab.datagen.errors import InputError
from trunklab.datagen.io.card import write_card
from trunklab.datagen.io.provenance import git_commit, package_version
from trunklab.datagen.io.schema import SCHEMA_VERSION
from trunklab.datagen.io.shards import (
    complete_shards,
    read_manifest,
    remove_temporaries,
    shard_path,
    write_atomic_bytes,
    write_manifest,
    write_shard,
)
from trunklab.sweeps.adapters import Adapter, get_adapter
from trunklab.sweeps.definition import Definition, load_definition
from trunklab.sweeps.distributions import describe
from trunklab.sweeps.execution import connect, iter_dask, iter_pool, iter_serial
from trunklab.sweeps.plan import rows_per_shard, shard_tasks


def provenance(definition: Definition, adapter: Adapter) -> dict:
    return {
        "definition_sha256": definition.sha256,
        "definition_name": definition.name,
        "seed": definition.seed,
        "sampler": definition.sampler,
        "n_samples": definition.n_samples,
        "swept": definition.swept,
        "parameters": {n: describe(d) for n, d in definition.parameters},
        "correlations": [list(c) for c in definition.correlations],
        "effects": dict(definition.effects),
        **({"plugins": list(definition.plugins)} if definition.plugins else {}),
        "package_version": package_version(),
        "git_commit": git_commit(),
        "model_configuration": adapter.configuration(definition),
    }


def manifest_of(definition: Definition, tasks) -> dict:
    return {
        "format": "trunklab-sweep",
        "schema_version": SCHEMA_VERSION,
        "definition_name": definition.name,
        "definition_sha256": definition.sha256,
        "model": definition.model,
        "n_shards": len(tasks),
        "n_rows": sum(rows_per_shard(tasks).values()),
    }


def check_out_dir(out: Path, manifest: dict, resume: bool) -> None:
    """Refuse an ``--out`` that holds anything but this very sweep (and this sweep, too,
    unless resuming), before anything is written."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    if not out.exists() or not any(out.iterdir()):
        return
    existing = read_manifest(out)
    if existing is None:
        raise InputError(f"--out {out}: not empty and holds no trunklab sweep; choose another --out")
    same = all(existing.get(k) == manifest[k] for k in ("definition_sha256", "n_rows", "n_shards"))
    if not same:
        raise InputError(
            f"--out {out}: holds a different sweep ({existing.get('definition_name')!r}, "
            f"definition {str(existing.get('definition_sha256'))[:12]}); choose another --out"
        )
    if not resume:
        raise InputError(f"--out {out}: already holds this sweep; pass --resume to complete it")


def run_sweep(
    definition_path: str | Path,
    out_dir: str | Path,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    adapter: Adapter | None = None,
) -> Path:
    """Run a sweep into ``out_dir`` and return it. ``workers=1`` computes in this process,
    ``workers>1`` on a local process pool, ``scheduler`` on a Dask cluster."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers: expected an integer >= 1, got {workers!r}")
    definition = load_definition(definition_path, adapter)
    adapter = adapter or get_adapter(definition.model)
    tasks = shard_tasks(definition, adapter)
    schema = adapter.layout(definition).arrow_schema(provenance(definition, adapter))
    out = Path(out_dir)
    manifest = manifest_of(definition, tasks)
    check_out_dir(out, manifest, resume)
    client = connect(scheduler) if scheduler else None  # a bad address fails before any write

    out.mkdir(parents=True, exist_ok=True)
    remove_temporaries(out)
    write_manifest(out, manifest)
    # The definition travels with its data: its bytes hash to the provenance's
    # definition_sha256, so the database can be regenerated (or its physics rerun) from itself.
    write_atomic_bytes(out / "definition.toml", Path(definition.path).read_bytes())
    done = complete_shards(out, rows_per_shard(tasks))
    todo = [t for t in tasks if t.index not in done]
    if client is not None:
        results = iter_dask(todo, client)
    elif workers > 1 and len(todo) > 1:
        adapter.warm(definition)  # before the fork: every worker inherits the caches
        results = iter_pool(todo, min(workers, len(todo)))
    else:
        results = iter_serial(todo)

    from trunklab.datagen.progress import progress_bar

    n_todo = sum(len(t.samples) for t in todo)
    sizes = {t.index: len(t.samples) for t in todo}
    with progress_bar(total=n_todo, unit="sample", desc=definition.name, enabled=progress) as bar:
        for index, table in results:
            write_shard(table.replace_schema_metadata(schema.metadata), shard_path(out, index))
            bar.update(sizes[index])
    write_card(out, title=definition.name, description=definition.description)
    return out


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
