"""Parquet databases: schema and metadata, atomic shards, the shard ledger, dataset card,
streaming readers."""

from trunklab.datagen.io.card import compute_stats, write_card
from trunklab.datagen.io.dataset import DatasetInfo, content_sha256, iter_batches, open_dataset, read_table
from trunklab.datagen.io.ledger import seal_database, verify_database
from trunklab.datagen.io.schema import SCHEMA_VERSION, TableLayout, decode_metadata, rows_to_table

__all__ = [
    "SCHEMA_VERSION",
    "DatasetInfo",
    "TableLayout",
    "compute_stats",
    "content_sha256",
    "decode_metadata",
    "iter_batches",
    "open_dataset",
    "read_table",
    "rows_to_table",
    "seal_database",
    "verify_database",
    "write_card",
]
