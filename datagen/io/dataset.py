"""Reading a trunklab database without loading it whole.

``open_dataset(dir)`` returns a :class:`DatasetInfo` (decoded ``trunklab.*`` metadata, the
Arrow schema, the shard files); ``iter_batches(dir, columns=...)`` streams record batches
shard by shard, which is how surrogate training reads databases larger than memory.
``content_sha256(dir)`` recomputes the data hash that the card's ``stats.json`` records.
Every read verifies the shards' page checksums; a damaged shard is an :class:`InputError`
naming it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from trunklab.datagen.errors import InputError
from trunklab.datagen.io.schema import decode_metadata
from trunklab.datagen.io.shards import DATA_DIR, open_shard, read_shard, shard_files


@dataclass(frozen=True)
class DatasetInfo:
    path: Path
    metadata: dict  # schema_version, model, labels, inputs, outputs, series, provenance
    schema: pa.Schema
    files: tuple[Path, ...]

    @property
    def n_rows(self) -> int:
        return sum(open_shard(f).metadata.num_rows for f in self.files)

    def series_length(self, column: str) -> int:
        return self.schema.field(column).type.list_size


def open_dataset(path: str | Path) -> DatasetInfo:
    path = Path(path)
    files = tuple(shard_files(path))
    if not files:
        raise InputError(f"{path}: no database shards under {DATA_DIR}/ (not a trunklab database)")
    schema = open_shard(files[0]).schema_arrow
    try:
        metadata = decode_metadata(schema)
    except (ValueError, UnicodeDecodeError):
        raise InputError(f"{files[0]}: trunklab.* metadata is not valid JSON") from None
    if "schema_version" not in metadata:
        raise InputError(f"{files[0]}: no trunklab.schema_version metadata")
    return DatasetInfo(path=path, metadata=metadata, schema=schema, files=files)


def iter_batches(
    path: str | Path, columns: Sequence[str] | None = None, batch_size: int = 4096
) -> Iterator[pa.RecordBatch]:
    """Record batches of the database in (sample_id, condition_id) order, one shard at a time."""
    info = open_dataset(path)
    if columns is not None:
        unknown = [c for c in columns if c not in info.schema.names]
        if unknown:
            raise InputError(f"{path}: no column(s) {', '.join(unknown)}")
    for file in info.files:
        batches = open_shard(file).iter_batches(batch_size=batch_size, columns=columns)
        try:
            yield from batches
        except (OSError, pa.ArrowException) as exc:
            raise InputError(f"{file}: damaged shard ({str(exc).splitlines()[0][:160]})") from None


def read_table(path: str | Path, columns: Sequence[str] | None = None) -> pa.Table:
    info = open_dataset(path)
    tables = [read_shard(f, columns=columns) for f in info.files]
    return pa.concat_tables(tables).replace_schema_metadata(info.schema.metadata)


def table_digest(table: pa.Table) -> bytes:
    """Bytes identifying a table's data: Arrow IPC of its columns, metadata stripped."""
    table = table.replace_schema_metadata(None).combine_chunks()
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    return sink.getvalue().to_pybytes()


def content_sha256(path: str | Path) -> str:
    """SHA-256 over the shards' data in shard order; provenance metadata is excluded so that
    the hash says whether two databases hold the same numbers, whoever made them."""
    digest = hashlib.sha256()
    for file in open_dataset(path).files:
        digest.update(table_digest(read_shard(file)))
    return digest.hexdigest()
