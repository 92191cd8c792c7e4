"""Open a sweep database directory and read its contract from the Parquet metadata.

A database is a directory of Parquet shards (possibly hive-partitioned) plus ``README.md``
and ``stats.json``. Its Arrow schema carries the key-value metadata ``trunklab.schema_version``,
``trunklab.model`` (human|elephant), ``trunklab.inputs``, ``trunklab.outputs`` and
``trunklab.series`` (JSON lists of column names) and ``trunklab.provenance`` (JSON).
:func:`open_database` checks that contract and returns a :class:`Database`; every violation is
an :class:`~trunklab.datagen.errors.InputError` naming the field. Every scan verifies the
shards' Parquet page checksums; ``open_database(path, verify=True)`` (what training and
evaluation use) first checks every shard's bytes against the database's ledger and card
(:func:`trunklab.datagen.io.ledger.verify_database`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds

from trunklab.datagen.errors import InputError
from trunklab.datagen.families import family_names

#: The database schema versions this package reads.
#: Version 1 elephant databases store only the unsigned curvature norm, which the elephant
#: surrogates and laws no longer use.
SUPPORTED_SCHEMA_VERSIONS = ("2",)
_META_PREFIX = "trunklab."
#: Columns that name a sample when several rows share one subject or trunk, most specific
#: grouping first; the split uses the first one present so no subject leaks across splits.
GROUP_COLUMNS = ("subject_id", "trunk_id", "sample_id")


@dataclass(frozen=True)
class Database:
    """What a sweep database declares about itself."""

    path: Path
    model: str  # "human" or "elephant"
    schema_version: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    series: tuple[str, ...]
    provenance: dict
    content_sha256: str
    group_column: str  # the column the train/val/test split hashes
    schema: pa.Schema

    def dataset(self) -> ds.Dataset:
        return _dataset(self.path)

    def width(self, column: str) -> int:
        """1 for a scalar column, the list size for a fixed-size list column."""
        field = self.schema.field(column)
        if pa.types.is_fixed_size_list(field.type):
            return field.type.list_size
        if pa.types.is_list(field.type) or pa.types.is_large_list(field.type):
            raise InputError(
                f"column {column!r}: variable-length list; series must be fixed-size lists"
            )
        return 1

    def has(self, column: str) -> bool:
        return column in self.schema.names


_VERIFIED_PARQUET = ds.ParquetFileFormat(
    default_fragment_scan_options=ds.ParquetFragmentScanOptions(page_checksum_verification=True))


def _dataset(path: Path) -> ds.Dataset:
    # Only finished *.parquet shards count: README.md, stats.json and the temporary names
    # shards are written under before their atomic rename are not data.
    shards = sorted(
        str(p) for p in path.rglob("*.parquet") if not p.name.startswith((".", "_"))
    )
    try:
        return ds.dataset(
            shards,
            format=_VERIFIED_PARQUET,
            partitioning=ds.partitioning(flavor="hive"),
            partition_base_dir=str(path),
        )
    except (OSError, pa.ArrowException) as exc:
        raise InputError(f"--db {path}: a shard is not readable Parquet "
                         f"({str(exc).splitlines()[0][:160]})") from None


def open_database(path: str | Path, expect_model: str | None = None, verify: bool = False) -> Database:
    """Read and check a database's metadata; ``expect_model`` rejects the other model;
    ``verify`` checks every shard against the ledger and the card first."""
    root = Path(path)
    if not root.is_dir():
        raise InputError(f"--db {path}: not a directory")
    if not any(root.rglob("*.parquet")):
        raise InputError(f"--db {path}: no Parquet shards in the database directory")
    if verify:
        from trunklab.datagen.io.ledger import verify_database

        verify_database(root)
    dataset = _dataset(root)
    schema = dataset.schema
    raw = {k.decode(): v.decode() for k, v in (schema.metadata or {}).items()}
    if not raw:
        # A union of shards can drop metadata; the first shard always carries it.
        import pyarrow.parquet as pq

        first = sorted(root.rglob("*.parquet"))[0]
        try:
            raw = {k.decode(): v.decode() for k, v in (pq.read_schema(first).metadata or {}).items()}
        except (OSError, pa.ArrowException, UnicodeDecodeError):
            raise InputError(f"--db {path}: {first.name} is not readable Parquet") from None
    meta = {k[len(_META_PREFIX):]: v for k, v in raw.items() if k.startswith(_META_PREFIX)}

    version = meta.get("schema_version")
    if version is None:
        raise InputError(f"--db {path}: metadata trunklab.schema_version is missing")
    if version not in SUPPORTED_SCHEMA_VERSIONS:
        raise InputError(
            f"--db {path}: trunklab.schema_version {version!r} is not supported "
            f"(supported: {', '.join(SUPPORTED_SCHEMA_VERSIONS)})"
        )
    model = meta.get("model")
    if model not in family_names():
        raise InputError(f"--db {path}: trunklab.model {model!r} is not one of {', '.join(family_names())}")
    if expect_model is not None and model != expect_model:
        raise InputError(f"--db {path}: holds the {model} model, not {expect_model}")

    def _names(key: str) -> tuple[str, ...]:
        try:
            names = json.loads(meta.get(key, "[]"))
        except json.JSONDecodeError:
            raise InputError(f"--db {path}: trunklab.{key} is not a JSON list") from None
        if not isinstance(names, list):
            raise InputError(f"--db {path}: trunklab.{key} is not a JSON list")
        return tuple(str(n) for n in names)

    try:
        provenance = json.loads(meta.get("provenance", "{}"))
    except json.JSONDecodeError:
        provenance = {}
    for column in ("sample_id", "status"):
        if column not in schema.names:
            raise InputError(f"--db {path}: column {column!r} is missing")
    group = next(c for c in GROUP_COLUMNS if c in schema.names)
    return Database(
        path=root,
        model=model,
        schema_version=version,
        inputs=_names("inputs"),
        outputs=_names("outputs"),
        series=_names("series"),
        provenance=provenance if isinstance(provenance, dict) else {},
        content_sha256=_content_hash(root),
        group_column=group,
        schema=schema,
    )


def _content_hash(root: Path) -> str:
    """The database's declared content hash (stats.json); absent → hash the shard bytes."""
    stats = root / "stats.json"
    if stats.is_file():
        try:
            value = json.loads(stats.read_text()).get("content_sha256")
        except (json.JSONDecodeError, AttributeError):
            value = None
        if isinstance(value, str) and value:
            return value
    import hashlib

    digest = hashlib.sha256()
    for shard in sorted(root.rglob("*.parquet")):
        digest.update(shard.relative_to(root).as_posix().encode())
        digest.update(shard.read_bytes())
    return digest.hexdigest()
