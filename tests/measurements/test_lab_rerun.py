"""Markers, fitted centres and ring residuals logged to Rerun by ``measurements convert --rrd``.

A ring with one marker pushed 5 mm out of its circle in a known frame must show that frame's
residual (computed here from the geometry) in that section's series, and nowhere else.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lab_writers as lw  # noqa: E402

from trunklab.datagen.cli import main  # noqa: E402
from trunklab.datagen.viz.readback import read_rrd, scalar_values  # noqa: E402


def test_convert_logs_markers_centres_and_the_residual_of_a_bad_ring(tmp_path, capsys):
    n_t = 12
    z = -np.linspace(0.0, 1.8, 10)
    phi = 2 * np.pi * np.arange(8) / 8
    markers = {}
    for s in range(10):
        ring = np.stack([0.05 * np.cos(phi), 0.05 * np.sin(phi), np.full(8, z[s])], axis=-1)  # m
        for k in range(8):
            markers[f"S{s + 1}_{k}"] = np.tile(ring[k] * 1e3, (n_t, 1))
    markers["S4_0"] = markers["S4_0"].copy()
    markers["S4_0"][6, 0] += 5.0  # frame 6: one marker 5 mm outward in the ring's plane
    lw.write_c3d(tmp_path / "r.c3d", markers=markers, point_rate=100.0, point_unit="mm")
    (tmp_path / "r.toml").write_text('model = "elephant"\n[sections]\n' + "".join(
        f"{s} = [" + ", ".join(f'"S{s}_{k}"' for k in range(8)) + "]\n" for s in range(1, 11)), encoding="utf-8")
    code = main(["measurements", "convert", str(tmp_path / "r.c3d"), "--map", str(tmp_path / "r.toml"),
                 "--out", str(tmp_path / "b.parquet"), "--rrd", str(tmp_path / "m.rrd")])
    assert code == 0, capsys.readouterr().err
    entities = read_rrd(tmp_path / "m.rrd")
    assert {"/lab/r/markers", "/lab/r/centres", "/lab/r/backbone"} <= set(entities)
    assert entities["/lab/r/markers"].n_rows == n_t
    bad = scalar_values(entities["/lab/r/ring_residual_mm/section_04"])
    good = scalar_values(entities["/lab/r/ring_residual_mm/section_05"])
    assert bad.shape == (n_t,) and np.all(good < 1e-6)
    assert np.all(np.delete(bad, 6) < 1e-6)
    # The fitted centre and radius absorb part of the push; a circle through 7 markers with one
    # 5 mm out leaves an RMS radial deviation between 5/8 and 5/sqrt(8) mm.
    assert 5.0 / 8 < bad[6] < 5.0 / np.sqrt(8)
