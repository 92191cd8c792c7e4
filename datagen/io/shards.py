"""Atomic Parquet shards and the sweep manifest of a database directory.

Layout (docs/data_format.md)::

    DIR/sweep.json               manifest: which sweep this directory holds
    DIR/data/part-00000.parquet  one shard per block of samples, all conditions of each
    DIR/README.md, DIR/stats.json  the dataset card, written when every shard is present

A shard is written to a hidden temporary name in the same folder, flushed, and renamed with
``os.replace``; the rename is atomic on one filesystem, so a killed sweep leaves whole shards
or none, never a truncated one. Readers glob ``data/*.parquet`` and never see temporaries.

Every data page carries a CRC-32 (Parquet page checksums, ``write_page_checksum``), and
:func:`open_shard` / :func:`read_shard` verify them on read: a flipped byte is an
:class:`InputError` naming the shard, never numbers read back silently wrong. What each shard
must be is recorded in the ledger (:mod:`trunklab.datagen.io.ledger`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from trunklab.datagen.errors import InputError

DATA_DIR = "data"
MANIFEST = "sweep.json"
COMPRESSION = "zstd"


def shard_path(out_dir: Path, index: int) -> Path:
    return Path(out_dir) / DATA_DIR / f"part-{index:05d}.parquet"


def write_atomic_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def write_shard(table: pa.Table, path: Path) -> int:
    """Write ``table`` to ``path`` atomically; returns the file size in bytes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    # One row group per shard: shards are small, and one group keeps the bytes independent
    # of the writer's batching.
    try:
        pq.write_table(table, tmp, compression=COMPRESSION, row_group_size=max(1, table.num_rows),
                       write_page_checksum=True)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)  # a full disk or a kill leaves no half-written temporary
        raise
    return path.stat().st_size


def open_shard(path: Path) -> pq.ParquetFile:
    """A shard opened for reading with its page checksums verified as pages are decoded."""
    try:
        return pq.ParquetFile(path, page_checksum_verification=True)
    except (OSError, pa.ArrowException) as exc:
        raise InputError(f"{path}: not a readable Parquet shard ({_reason(exc)})") from None


def read_shard(path: Path, columns=None) -> pa.Table:
    """The whole shard, every page checksum verified."""
    try:
        return pq.read_table(path, columns=columns, page_checksum_verification=True)
    except (OSError, pa.ArrowException) as exc:
        raise InputError(f"{path}: damaged or not a Parquet shard ({_reason(exc)})") from None


def _reason(exc: Exception) -> str:
    return str(exc).splitlines()[0][:160] if str(exc) else exc.__class__.__name__


def shard_files(out_dir: Path) -> list[Path]:
    return sorted((Path(out_dir) / DATA_DIR).glob("part-*.parquet"))


def complete_shards(out_dir: Path, expected_rows: dict[int, int]) -> set[int]:
    """Indices of shards on disk whose footer is readable and whose row count is right.

    A quick look, not a verification: ``--resume`` trusts only shards that match the ledger
    (:func:`trunklab.sweeps.runner.verified_shards`)."""
    done = set()
    for index, n_rows in expected_rows.items():
        path = shard_path(out_dir, index)
        if not path.exists():
            continue
        try:
            if pq.ParquetFile(path).metadata.num_rows == n_rows:
                done.add(index)
        except (OSError, pa.ArrowException):
            continue  # unreadable: recompute it
    return done


def remove_temporaries(out_dir: Path) -> None:
    """Temporaries of a killed run; they were never renamed, so they hold no valid shard."""
    for folder in (Path(out_dir), Path(out_dir) / DATA_DIR):
        if folder.is_dir():
            for tmp in folder.glob(".*.tmp"):
                tmp.unlink(missing_ok=True)


def read_manifest(out_dir: Path) -> dict | None:
    path = Path(out_dir) / MANIFEST
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def write_manifest(out_dir: Path, manifest: dict) -> None:
    write_atomic_bytes(Path(out_dir) / MANIFEST, json.dumps(manifest, indent=2).encode())
