"""The database format: fixed schema with failures as rows, metadata, atomic shards, the
content hash, the card's statistics, and the three outside readers."""

import json
import math

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.io import TableLayout, content_sha256, iter_batches, open_dataset, read_table, rows_to_table, write_card
from trunklab.datagen.io.schema import decode_metadata
from trunklab.datagen.io.shards import complete_shards, remove_temporaries, shard_path, write_shard

LAYOUT = TableLayout(model="human", labels=("subject",), inputs={"mass_kg": 0, "forces_N": 3},
                     outputs=("d0_mm",), series={"x_mm": 5})


def rows(n, start=0, fail_every=3):
    out = []
    for i in range(start, start + n):
        row = {"sample_id": i, "condition_id": 0, "subject": "P1", "mass_kg": 60.0 + i,
               "forces_N": (1.0, 2.0, 3.0)}
        if i % fail_every == 0:
            row.update(status="failed", reason="solver")
        else:
            row.update(status="ok", reason=None, d0_mm=0.5 * i, x_mm=np.arange(5) * i)
        out.append(row)
    return out


def make_db(tmp_path, n_shards=3, per_shard=4, provenance=None):
    schema = LAYOUT.arrow_schema(provenance or {"seed": 1})
    for k in range(n_shards):
        write_shard(rows_to_table(rows(per_shard, k * per_shard), schema), shard_path(tmp_path, k))
    return tmp_path


def test_failed_rows_get_nan_outputs_and_fixed_length_series():
    table = rows_to_table(rows(3), LAYOUT.arrow_schema())
    assert table.column("d0_mm").to_pylist()[0] != table.column("d0_mm").to_pylist()[0]  # NaN
    series = table.column("x_mm").combine_chunks()
    assert pa.types.is_fixed_size_list(series.type) and series.type.list_size == 5
    assert series.type.value_type == pa.float32()
    assert np.isnan(series.flatten().to_numpy()[:5]).all()
    np.testing.assert_array_equal(series.flatten().to_numpy()[5:10], np.arange(5))


def test_metadata_round_trip(tmp_path):
    db = make_db(tmp_path, provenance={"seed": 9, "sampler": "lhs"})
    meta = decode_metadata(pq.read_schema(shard_path(db, 0)))
    assert meta["schema_version"] == "2" and meta["model"] == "human"
    assert meta["inputs"] == ["mass_kg", "forces_N"] and meta["outputs"] == ["d0_mm"]
    assert meta["series"] == ["x_mm"] and meta["labels"] == ["subject"]
    assert meta["provenance"] == {"seed": 9, "sampler": "lhs"}


def test_atomic_writes_leave_no_temporaries_and_damaged_shards_are_detected(tmp_path):
    db = make_db(tmp_path)
    assert not list(db.rglob(".*.tmp"))
    (db / "data" / ".part-00003.parquet.999.tmp").write_bytes(b"half a shard")
    shard_path(db, 1).write_bytes(shard_path(db, 1).read_bytes()[:100])  # truncated
    assert complete_shards(db, {0: 4, 1: 4, 2: 4, 3: 4}) == {0, 2}
    assert complete_shards(db, {0: 5}) == set()  # wrong row count
    remove_temporaries(db)
    assert not list(db.rglob(".*.tmp"))


def test_content_hash_is_about_data_not_metadata(tmp_path):
    a = content_sha256(make_db(tmp_path / "a", provenance={"git_commit": "x"}))
    b = content_sha256(make_db(tmp_path / "b", provenance={"git_commit": "y"}))
    assert a == b
    db = make_db(tmp_path / "c")
    table = pq.read_table(shard_path(db, 2))
    mass = table.column("mass_kg").to_numpy().copy()
    mass[1] += 1e-9
    write_shard(table.set_column(table.schema.get_field_index("mass_kg"), "mass_kg",
                                 pa.array(mass)), shard_path(db, 2))
    assert content_sha256(db) != a


def test_card_statistics_match_numpy(tmp_path):
    db = make_db(tmp_path)
    stats = write_card(db, "t", "a test database")
    assert json.loads((db / "stats.json").read_text()) == stats
    df = read_table(db).to_pandas()
    d0 = df.d0_mm.to_numpy()
    finite = d0[np.isfinite(d0)]
    col = stats["columns"]["d0_mm"]
    assert col["count"] == finite.size and col["n_nonfinite"] == d0.size - finite.size
    assert col["mean"] == pytest.approx(finite.mean()) and col["std"] == pytest.approx(finite.std())
    assert (col["min"], col["max"]) == (finite.min(), finite.max())
    assert stats["n_rows"] == 12 and stats["n_ok"] == 8 and stats["n_failed"] == 4
    assert stats["content_sha256"] == content_sha256(db)
    assert "| `x_mm` |" in (db / "README.md").read_text()


def test_pandas_polars_duckdb_read_it_as_is(tmp_path):
    import duckdb
    import pandas as pd
    import polars as pl

    db = make_db(tmp_path)
    frame = pd.read_parquet(db / "data")
    assert len(frame) == 12 and list(frame.x_mm.iloc[1]) == [0, 1, 2, 3, 4]
    lazy = pl.read_parquet(str(db / "data" / "*.parquet"))
    assert lazy.schema["x_mm"] == pl.Array(pl.Float32, 5) and lazy.height == 12
    pattern = str(db / "data" / "*.parquet")
    value = duckdb.sql(f"SELECT x_mm[3] FROM read_parquet('{pattern}') WHERE sample_id = 2").fetchall()[0]
    assert value[0] == pytest.approx(2 * 2)  # 1-based: x_mm[3] is element 2 of sample 2
    kv = duckdb.sql(f"SELECT key, value FROM parquet_kv_metadata('{shard_path(db, 0)}')").fetchall()
    decoded = {k.decode(): v.decode() for k, v in kv}
    assert decoded["trunklab.schema_version"] == "2"
    assert json.loads(decoded["trunklab.series"]) == ["x_mm"]


def test_streaming_reads_in_order_without_loading_all(tmp_path):
    db = make_db(tmp_path)
    batches = list(iter_batches(db, columns=["sample_id", "x_mm"], batch_size=3))
    assert len(batches) >= 4 and all(b.num_rows <= 3 for b in batches)
    ids = np.concatenate([b.column("sample_id").to_numpy() for b in batches])
    np.testing.assert_array_equal(ids, np.arange(12))
    info = open_dataset(db)
    assert info.n_rows == 12 and info.series_length("x_mm") == 5 and len(info.files) == 3
    with pytest.raises(InputError, match="no column"):
        next(iter_batches(db, columns=["nope"]))
    with pytest.raises(InputError, match="not a trunklab database"):
        open_dataset(tmp_path / "empty")
    assert not math.isnan(info.metadata["provenance"]["seed"])
