"""The data path: split by sample, streaming, normalisation, the per-newton encoding."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from trunklab.surrogates.data import SampleSplit, iter_minibatches, load_split, split_for, split_statistics
from trunklab.surrogates.database import open_database
from trunklab.surrogates.models import build_spec
from tiny_databases import write_human_db


def _table(db_dir):
    """The whole database read independently of the surrogate data path."""
    shards = sorted((db_dir / "data").glob("*.parquet"))
    return pd.concat([pq.read_table(p).to_pandas() for p in shards], ignore_index=True)


def test_every_row_of_a_sample_lands_in_one_split(human_db):
    db = open_database(human_db)
    spec = build_spec("human-forward", db)
    fractions = SampleSplit()
    members = {}
    for split in ("train", "val", "test"):
        _, _, raw = load_split(db, spec, split, fractions)
        members[split] = set(raw["_group"].tolist())
    assert not (members["train"] & members["val"]) and not (members["train"] & members["test"])
    assert not (members["val"] & members["test"])
    # every usable row of the database is in exactly one split
    table = _table(human_db)
    ok = table[table.status == "ok"]
    n = sum(len(load_split(db, spec, s, fractions)[0]) for s in ("train", "val", "test"))
    assert n == len(ok)


def test_split_does_not_depend_on_shard_layout_or_row_order(tmp_path):
    a = write_human_db(tmp_path / "a", n_subjects=40, n_shards=1)
    b = write_human_db(tmp_path / "b", n_subjects=40, n_shards=7)
    spec = build_spec("human-forward", open_database(a))
    fractions = SampleSplit()
    for split in ("train", "test"):
        ga = load_split(open_database(a), spec, split, fractions)[2]["_group"]
        gb = load_split(open_database(b), spec, split, fractions)[2]["_group"]
        assert sorted(ga.tolist()) == sorted(gb.tolist())


def test_streamed_statistics_equal_the_whole_table_statistics(human_db):
    db = open_database(human_db)
    spec = build_spec("human-forward", db)
    fractions = SampleSplit()
    input_norm, output_norm, counts = split_statistics(db, spec, fractions)
    table = _table(human_db)
    ok = table[table.status == "ok"]
    train = ok[fractions.codes(ok.sample_id.to_numpy()) == 0]
    assert counts["train"] == len(train)
    np.testing.assert_allclose(input_norm.mean[:3], train[["age_y", "mass_kg", "height_cm"]].mean(), rtol=1e-10)
    np.testing.assert_allclose(input_norm.scale[:3], train[["age_y", "mass_kg", "height_cm"]].std(ddof=0), rtol=1e-8)
    # the series block shares one scale: the RMS deviation of displacement per newton
    per_newton = np.stack(train.t8_displacement_mm.to_numpy()) / train.force_max_N.to_numpy()[:, None]
    width = per_newton.shape[1]
    expected = np.sqrt(per_newton.var(axis=0).mean())
    np.testing.assert_allclose(output_norm.scale[:width], expected, rtol=1e-6)


def test_a_streamed_epoch_yields_every_training_row_once(human_db):
    db = open_database(human_db)
    spec = build_spec("human-forward", db)
    fractions = SampleSplit()
    x_train = load_split(db, spec, "train", fractions)[0]
    batches = list(iter_minibatches(db, spec, fractions, np.random.default_rng(1), batch_size=16, buffer_rows=40))
    x_stream = np.concatenate([x for x, _ in batches])
    assert len(x_stream) == len(x_train)
    key = lambda m: m[np.lexsort(m.T[::-1])]  # noqa: E731 - sort rows to compare as multisets
    np.testing.assert_array_equal(key(x_stream), key(x_train))
    assert not np.array_equal(x_stream, x_train)  # and they were shuffled


def test_per_newton_encoding_makes_a_linear_response_force_independent(human_db):
    """A linear structure's displacement is proportional to its load, so the encoded target of
    one subject is the same at 90, 100 and 120 N when no nonlinear effect is on."""
    db = open_database(human_db)
    spec = build_spec("human-forward", db)
    _, y, raw = load_split(db, spec, "train", SampleSplit())
    width = spec.outputs[0].width
    baseline = raw["effect_stiffness_softening"] == 0
    for sample in np.unique(raw["_group"][baseline])[:5]:
        rows = np.flatnonzero((raw["_group"] == sample) & baseline)
        if len(rows) < 2:
            continue
        spread = np.ptp(y[rows, :width], axis=0).max() / np.abs(y[rows, :width]).max()
        assert spread < 1e-6


def test_failed_rows_are_skipped(human_db):
    db = open_database(human_db)
    spec = build_spec("human-forward", db)
    for split in ("train", "val", "test"):
        _, y, _ = load_split(db, spec, split, SampleSplit())
        assert np.isfinite(y).all()


@pytest.mark.parametrize("name", ["human-forward", "human-inverse"])
def test_specs_resolve_against_the_declared_roles(human_db, name):
    spec = build_spec(name, open_database(human_db))
    columns = {b.column for b in spec.inputs}
    if name == "human-forward":
        assert "effect_stiffness_softening" in columns  # optional effect strengths are used
    else:
        assert spec.zero_columns == ("effect_stiffness_softening",)  # a baseline calibrator
        assert {b.column for b in spec.outputs} == {"stiffness_scale", "mass_scale", "damping_ratio"}


def test_a_small_database_still_gets_every_split(tmp_path):
    db = open_database(write_human_db(tmp_path / "small", n_subjects=16))
    spec = build_spec("human-forward", db)
    split = split_for(db, val_fraction=0.15, test_fraction=0.15)
    samples = {s: set(load_split(db, spec, s, split)[2]["_group"].tolist()) for s in ("train", "val", "test")}
    assert len(samples["test"]) == 2 and len(samples["val"]) == 2  # round(0.15 * 16)
    assert len(samples["train"]) == 12
