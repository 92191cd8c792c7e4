"""The calibration cache returns exactly what was stored, and its key follows the table."""

from __future__ import annotations

from trunklab.datagen.human import calibration_cache
from trunklab.datagen.human.parameters import TrunkParameters
from trunklab.datagen.human.table import SHIPPED_TABLE2


def test_round_trip_is_exact(tmp_path, monkeypatch):
    monkeypatch.setenv("TRUNKLAB_CACHE_DIR", str(tmp_path))
    params = TrunkParameters(stiffness_scale=1.8025337954976531, mass_scale=0.348077306348, damping_ratio=0.25)
    key = calibration_cache.cache_key(SHIPPED_TABLE2, "P1", "per_subject", None)
    assert calibration_cache.load(key) is None
    calibration_cache.store(key, params)
    assert calibration_cache.load(key) == params


def test_key_depends_on_table_and_request(tmp_path):
    edited = tmp_path / "table2.csv"
    edited.write_bytes(SHIPPED_TABLE2.read_bytes() + b"\n")
    keys = {
        calibration_cache.cache_key(SHIPPED_TABLE2, "P1", "per_subject", None),
        calibration_cache.cache_key(edited, "P1", "per_subject", None),
        calibration_cache.cache_key(SHIPPED_TABLE2, "P2", "per_subject", None),
        calibration_cache.cache_key(SHIPPED_TABLE2, "P1", "per_load_case", 100.0),
    }
    assert len(keys) == 4


def test_unreadable_entry_is_ignored(tmp_path, monkeypatch):
    monkeypatch.setenv("TRUNKLAB_CACHE_DIR", str(tmp_path))
    key = "deadbeef"
    (tmp_path / "calibration").mkdir()
    (tmp_path / "calibration" / f"{key}.json").write_text("{not json")
    assert calibration_cache.load(key) is None
