"""A large measurement file shows progress on each long step, and reads the same with it.

The size above which progress is shown is lowered here, so that a small file takes the
large-file path: the bytes the progress bar counts must be the file's bytes, one trial-check
bar must cover every trial, and the loaded arrays must be identical to those read without
progress (the counting reader is only a window on the bytes pyarrow reads).
"""

from __future__ import annotations

import numpy as np
import pytest

from test_measurement_corpus import bending_backbone, sdof_series

import trunklab.datagen.measurements.tables as tables
from trunklab.datagen.measurements.elephant_backbone import load_elephant_backbone
from trunklab.datagen.measurements.human_series import load_human_series


class _Recorder:
    """Stands in for the tqdm bar: records what each bar was told."""

    bars: list = []

    def __init__(self, iterable=None, *, enabled=True, total=None, desc="", **options):
        self.iterable, self.desc, self.n, self.enabled = iterable, desc, 0, enabled
        self.total = len(iterable) if total is None and iterable is not None else total
        _Recorder.bars.append(self)

    def __iter__(self):
        for item in self.iterable:
            self.n += 1
            yield item

    def update(self, n):
        self.n += n

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@pytest.fixture
def recorded(monkeypatch):
    _Recorder.bars = []
    monkeypatch.setattr(tables, "progress_bar", _Recorder)
    monkeypatch.setattr(tables, "LONG_INPUT_BYTES", 10_000)
    return _Recorder.bars


@pytest.mark.parametrize("kind", ["human", "elephant"])
def test_a_long_file_reports_its_bytes_and_trials_and_reads_the_same(tmp_path, recorded, kind):
    path = tmp_path / f"{kind}.csv"
    frame = sdof_series() if kind == "human" else bending_backbone()
    frame.to_csv(path, index=False)
    load = load_human_series if kind == "human" else load_elephant_backbone
    quiet = load(path, progress=False)
    assert all(bar.enabled is False for bar in recorded)  # no progress asked: none drawn
    recorded.clear()
    loud = load(path)
    reading, checking = recorded
    assert reading.desc.startswith(f"reading {kind}.csv") and reading.total == path.stat().st_size
    assert reading.n == path.stat().st_size  # every byte pyarrow read went through the counter
    assert checking.desc.startswith("checking") and checking.n == checking.total == len(loud.trials)
    for a, b in zip(quiet.trials, loud.trials, strict=True):
        np.testing.assert_array_equal(a.t_s, b.t_s)
        fields = ("force_N", "displacement_m") if kind == "human" else ("positions_m",)
        for field in fields:
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_small_file_shows_no_progress(tmp_path, monkeypatch):
    _Recorder.bars = []
    monkeypatch.setattr(tables, "progress_bar", _Recorder)
    path = tmp_path / "small.csv"
    sdof_series().to_csv(path, index=False)
    assert path.stat().st_size < tables.LONG_INPUT_BYTES
    load_human_series(path)
    assert not [bar.desc for bar in _Recorder.bars if bar.desc.startswith("reading")]
    assert all(bar.enabled is False for bar in _Recorder.bars)  # the trial bar stays hidden


def test_the_columns_come_from_the_header_alone(tmp_path):
    path = tmp_path / "h.csv"
    sdof_series().to_csv(path, index=False)
    assert tables.table_columns(path) == list(sdof_series().columns)
    sdof_series().to_parquet(tmp_path / "h.parquet")
    assert tables.table_columns(tmp_path / "h.parquet") == list(sdof_series().columns)
