"""``run_sweep``: a definition in, a Parquet database directory out.

The runner validates everything before it writes anything (definition, derived inputs, the
output directory, the engine options), records a manifest, computes the missing shards on
the chosen engine, writes each one atomically as it arrives, and writes the dataset card
once every shard is present. Each shard's sha256, definition hash, seed and index go into
the ledger (:mod:`trunklab.datagen.io.ledger`) as it is written. ``resume=True`` keeps only
the shards whose bytes match their ledger line for this very definition and seed, and
recomputes (naming it on stderr) every other one, so a sweep killed at any point completes
with every row exactly once and a damaged or foreign shard is never certified. A full disk
is one line (an :class:`InputError`), the shards already written left whole and recorded.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from trunklab.datagen.errors import InputError
from trunklab.datagen.io.card import write_card
from trunklab.datagen.io.provenance import git_commit, package_version
from trunklab.datagen.io.schema import SCHEMA_VERSION
from trunklab.datagen.io.ledger import append_entry, read_ledger, shard_entry, shard_mismatch
from trunklab.datagen.io.preflight import check_output_dir, write_error
from trunklab.datagen.io.shards import (
    DATA_DIR,
    read_manifest,
    remove_temporaries,
    shard_files,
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


#: Local pool processes; each forks the whole model, so thousands would exhaust the machine.
MAX_WORKERS = 256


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


def verified_shards(out: Path, definition: Definition, expected_rows: dict[int, int],
                    notice=None) -> set[int]:
    """Indices of the shards on disk that match their ledger line for this definition and
    seed; every other shard is reported to ``notice`` (default: stderr) and left to recompute.
    A Parquet file under ``data/`` that is no shard of this sweep is refused: readers would
    read it as data."""
    notice = notice or (lambda line: print(line, file=sys.stderr))
    names = {shard_path(out, i).name for i in expected_rows}
    for stray in shard_files(out):
        if stray.name not in names:
            raise InputError(f"--out {out}: {DATA_DIR}/{stray.name} is not a shard of this sweep; "
                             "move it away and rerun")
    ledger = read_ledger(out) or {}
    done = set()
    for index, n_rows in expected_rows.items():
        path = shard_path(out, index)
        if not path.exists():
            continue
        file = path.relative_to(out).as_posix()
        why = shard_mismatch(out, ledger.get(index), file, n_rows, definition.sha256, definition.seed)
        if why is None:
            done.add(index)
        else:
            notice(f"trunklab sweep: {file}: {why}; recomputing it")
    return done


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
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise InputError(f"--workers: expected an integer in [1, {MAX_WORKERS}], got {workers!r}")
    definition = load_definition(definition_path, adapter)
    adapter = adapter or get_adapter(definition.model)
    out = Path(out_dir)
    check_output_dir(out)  # before the samples are drawn: a bad --out costs nothing
    tasks = shard_tasks(definition, adapter)
    schema = adapter.layout(definition).arrow_schema(provenance(definition, adapter))
    manifest = manifest_of(definition, tasks)
    check_out_dir(out, manifest, resume)
    client = connect(scheduler) if scheduler else None  # a bad address fails before any write

    try:
        out.mkdir(parents=True, exist_ok=True)
        remove_temporaries(out)
        write_manifest(out, manifest)
        # The definition travels with its data: its bytes hash to the provenance's
        # definition_sha256, so the database can be regenerated (or its physics rerun) from itself.
        write_atomic_bytes(out / "definition.toml", Path(definition.path).read_bytes())
    except OSError as exc:
        raise write_error("--out", out, exc) from None
    expected_rows = rows_per_shard(tasks)
    done = verified_shards(out, definition, expected_rows)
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
    n_written = len(done)
    try:
        with progress_bar(total=n_todo, unit="sample", desc=definition.name, enabled=progress) as bar:
            for index, table in results:
                path = shard_path(out, index)
                try:
                    write_shard(table.replace_schema_metadata(schema.metadata), path)
                    append_entry(out, shard_entry(out, index, path, expected_rows[index],
                                                  definition.sha256, definition.seed))
                except OSError as exc:
                    raise write_error("--out", out, exc, f"{n_written} of {len(tasks)} shards are "
                                      "written and recorded; make room and rerun with --resume") from None
                n_written += 1
                bar.update(sizes[index])
    finally:
        if hasattr(results, "close"):
            results.close()  # stop the pool now, not when the generator is collected
    try:
        write_card(out, title=definition.name, description=definition.description)
    except OSError as exc:
        raise write_error("--out", out, exc, "every shard is written and recorded; make room "
                          "and rerun with --resume to write the card") from None
    return out


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
