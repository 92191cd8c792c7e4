"""Lab files written by the field's tools read back with every number, rate, label and unit.

The files are written in the tests with ezc3d (C3D), as OpenSim writes TRC, with scipy.io
(MAT v5) and as MATLAB writes v7.3 (HDF5) (tests/measurements/lab_writers.py, which never
imports trunklab); the readers must return exactly what was written (C3D stores 32-bit
floats, so there to float32 precision), gaps as NaN and dropped frames counted.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lab_writers as lw  # noqa: E402

from trunklab.datagen.measurements.lab import read_lab_file  # noqa: E402
from trunklab.datagen.measurements.lab.mapping import FileLayout  # noqa: E402

RNG = np.random.default_rng(7)


def _close32(a, b):
    np.testing.assert_allclose(a, b, rtol=2e-7, atol=1e-7 * np.nanmax(np.abs(b)))


def test_c3d_markers_and_analogs_with_their_rates_units_and_gaps(tmp_path):
    n_frames, per_frame = 40, 10
    markers = {"RING1_A": RNG.normal(500, 50, (n_frames, 3)), "RING1_B": RNG.normal(500, 50, (n_frames, 3))}
    markers["RING1_B"][12:17] = np.nan  # five frames not seen
    force = RNG.normal(0, 1, n_frames * per_frame)
    laser = RNG.normal(0.01, 0.001, n_frames * per_frame)
    path = lw.write_c3d(tmp_path / "t.c3d", {"Fx": (force, "N"), "Laser": (laser, "m")},
                        analog_rate=1000.0, markers=markers, point_rate=100.0, point_unit="mm")
    rec = read_lab_file(path, FileLayout())
    assert rec.format == "c3d" and set(rec.analogs) == {"Fx", "Laser"}
    fx, lz = rec.channel("Fx"), rec.channel("Laser")
    assert (fx.rate_hz, fx.unit, lz.unit) == (1000.0, "N", "m")
    _close32(fx.values, force)
    _close32(lz.values, laser)
    m = rec.markers
    assert m.labels == ("RING1_A", "RING1_B") and m.rate_hz == 100.0 and m.unit == "mm"
    _close32(m.track("RING1_A", "t"), markers["RING1_A"])
    lost = ~np.isfinite(m.track("RING1_B", "t")).all(axis=1)
    assert np.flatnonzero(lost).tolist() == [12, 13, 14, 15, 16]
    _close32(m.track("RING1_B", "t")[~lost], markers["RING1_B"][~lost])


def test_c3d_without_gaps_has_no_nan(tmp_path):
    markers = {f"M{k}": RNG.normal(0, 100, (25, 3)) for k in range(6)}
    rec = read_lab_file(lw.write_c3d(tmp_path / "m.c3d", markers=markers, point_rate=200.0), FileLayout())
    assert rec.analogs == {} and np.isfinite(rec.markers.positions).all()
    assert rec.markers.positions.shape == (25, 6, 3)


def test_trc_gaps_and_dropped_frames(tmp_path):
    rate = 120.0
    markers = {"tip": RNG.normal(0, 300, (30, 3)), "base": RNG.normal(0, 300, (30, 3))}
    markers["tip"][5:8] = np.nan
    path = lw.write_trc(tmp_path / "r.trc", markers, rate, unit="mm", dropped=(20, 21))
    rec = read_lab_file(path, FileLayout())
    m = rec.markers
    assert rec.format == "trc" and m.labels == ("tip", "base") and m.unit == "mm" and m.rate_hz == rate
    assert rec.dropped_frames == 2 and m.positions.shape == (30, 2, 3)
    expected = {k: v.copy() for k, v in markers.items()}
    for v in expected.values():
        v[[20, 21]] = np.nan  # a dropped frame is a frame no marker was seen in
    np.testing.assert_array_equal(m.track("tip", "r"), expected["tip"])
    np.testing.assert_array_equal(m.track("base", "r"), expected["base"])


@pytest.mark.parametrize("version", ["v5", "v73"])
def test_mat_files_with_struct_fields_and_a_time_vector(tmp_path, version):
    t = np.arange(300) / 2000.0
    force, laser = RNG.normal(50, 5, t.size), RNG.normal(3, 1, t.size)
    marker = RNG.normal(0, 1, (t.size, 3))
    variables = {"time": t, "trial": {"force": force, "laser": laser, "C7": marker}, "fs_note": np.array([1.0, 2.0])}
    writer = lw.write_mat_v5 if version == "v5" else lw.write_mat_v73
    path = writer(tmp_path / "m.mat", variables)
    rec = read_lab_file(path, FileLayout(time="time", time_unit="s", marker_unit="m"))
    assert {"trial.force", "trial.laser"} <= set(rec.analogs)
    ch = rec.channel("trial.force")
    assert ch.rate_hz == pytest.approx(2000.0) and ch.unit is None and ch.start_s == 0.0
    np.testing.assert_array_equal(ch.values, force)
    np.testing.assert_array_equal(rec.channel("trial.laser").values, laser)
    assert rec.markers.labels == ("trial.C7",) and rec.markers.unit == "m"
    np.testing.assert_array_equal(rec.markers.track("trial.C7", "m"), marker)


def test_mat_with_a_rate_and_dropped_time_stamps(tmp_path):
    t_ms = np.delete(np.arange(100) * 2.0, [40, 41, 42])  # 500 Hz, three samples lost
    force = RNG.normal(0, 1, t_ms.size)
    path = lw.write_mat_v5(tmp_path / "d.mat", {"t": t_ms, "F": force})
    rec = read_lab_file(path, FileLayout(time="t", time_unit="ms"))
    ch = rec.channel("F")
    assert rec.dropped_frames == 3 and ch.rate_hz == pytest.approx(500.0) and ch.values.size == 100
    assert np.isnan(ch.values[40:43]).all()
    np.testing.assert_array_equal(np.delete(ch.values, [40, 41, 42]), force)


def test_a_labs_csv_with_units_in_its_headers(tmp_path):
    n = 50
    data = {"Time (ms)": np.arange(n) * 1.0, "Load [kN]": RNG.normal(0.1, 0.01, n),
            "LED1_X": RNG.normal(0, 1, n), "LED1_Y": RNG.normal(0, 1, n), "LED1_Z": RNG.normal(0, 1, n)}
    import pandas as pd

    pd.DataFrame(data).to_csv(tmp_path / "lab.csv", index=False, float_format="%.17g")
    rec = read_lab_file(tmp_path / "lab.csv", FileLayout(time="Time (ms)", time_unit="ms"))
    load = rec.channel("Load [kN]")
    assert load.unit == "kN" and load.rate_hz == pytest.approx(1000.0)
    np.testing.assert_array_equal(load.values, data["Load [kN]"])
    np.testing.assert_array_equal(rec.markers.track("LED1", "lab"),
                                  np.column_stack([data["LED1_X"], data["LED1_Y"], data["LED1_Z"]]))
