"""Loaders: the schema checks, unit detection and the closed-form checks of Table 2 rows."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.elephant_backbone import elephant_backbone_from_frame, load_elephant_backbone
from trunklab.datagen.measurements.human_series import human_series_from_frame, load_human_series
from trunklab.datagen.measurements.human_table import load_human_table
from trunklab.datagen.measurements.noise import REALISTIC, parse_noise


def human_frame(n=200, force=100.0, disp_scale_mm=1.0):
    t = np.arange(n) / 2000.0
    f = np.where(t > 0.01, force, 0.0)
    d = 20.0 * (1 - np.exp(-t / 0.02)) * (t > 0.01) * disp_scale_mm
    return pd.DataFrame({
        "subject": "P1", "trial": "F100", "age_y": 28.0, "mass_kg": 68.0, "height_cm": 173.0,
        "force_max_N": force, "t_s": t, "force_N": f, "displacement_mm": d,
    })


def test_human_series_roundtrip_csv_and_parquet(tmp_path):
    frame = pd.concat([human_frame(), human_frame(force=60.0).assign(trial="F60")])
    frame["extra_column"] = 1  # unknown columns are allowed
    for name in ("m.csv", "m.parquet"):
        path = tmp_path / name
        frame.to_csv(path, index=False) if name.endswith("csv") else frame.to_parquet(path)
        series = load_human_series(path)
        assert [t.force_max_N for t in series.trials] == [60.0, 100.0]
        np.testing.assert_allclose(series.trials[1].displacement_m,
                                   frame[frame.trial == "F100"].displacement_mm * 1e-3)
        assert series.trials[0].dt_s == pytest.approx(5e-4)


@pytest.mark.parametrize("mutate, message", [
    (lambda f: f.drop(columns=["force_N"]), "missing column(s) force_N"),
    (lambda f: f.assign(displacement_mm=np.where(f.index == 5, np.nan, f.displacement_mm)), "NaN"),
    (lambda f: f.assign(t_s=f.t_s[::-1].to_numpy()), "t_s does not increase"),
    (lambda f: f.assign(displacement_mm=f.displacement_mm * 1e-3), "looks like metres"),
    (lambda f: f.assign(height_cm=1.73), "looks like metres"),
    (lambda f: f.assign(force_N=f.force_N * 1e-3, force_max_N=0.1), "kilonewtons"),
    (lambda f: f.assign(force_N="a lot"), "non-numeric"),
])
def test_human_series_bad_input_names_the_field(mutate, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        human_series_from_frame(mutate(human_frame()))


def test_file_errors(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_human_series(tmp_path / "absent.csv")
    (tmp_path / "m.txt").write_text("x")
    with pytest.raises(InputError, match="csv or .parquet"):
        load_human_series(tmp_path / "m.txt")


def test_table2_rows_checked_against_closed_forms(repo_root):
    frame, checks = load_human_table(repo_root / "datasets/experimental/human_trunk_table2.csv")
    by_row = {(c.subject, c.force_max_N): c for c in checks}
    p1_90 = by_row[("P1", 90.0)]
    # REFERENCE.md: f_n sqrt(1 - zeta^2) = 2.73 * sqrt(1 - 0.16^2) = 2.695 Hz against 2.02 Hz,
    # and F/d0 = 90 / 0.0205 = 4390 N/m against the printed 4604 N/m.
    assert p1_90.damped_vs_natural == pytest.approx(abs(2.02 - 2.73 * np.sqrt(1 - 0.16**2)) / 2.02)
    assert p1_90.stiffness_vs_force_overshoot == pytest.approx(abs(4604 - 90 / 0.0205) / 4604)
    assert not p1_90.usable
    # K = F/d0 holds for P2 to within 2 %, so those rows are usable.
    assert all(by_row[("P2", f)].stiffness_vs_force_overshoot < 0.02 for f in (90.0, 100.0, 120.0))
    assert all(by_row[("P2", f)].usable for f in (90.0, 100.0, 120.0))


def backbone_frame(scale=1.0, n_t=5):
    rows = []
    for k in range(n_t):
        for s in range(1, 11):
            rows.append(("T1", "B", k * 0.01, s, 0.2 * s * scale, 0.0, -0.01 * k * scale))
    return pd.DataFrame(rows, columns=["trial", "movement_class", "t_s", "section", "x_m", "y_m", "z_m"])


def test_elephant_backbone_shapes_and_units(tmp_path):
    path = tmp_path / "b.parquet"
    backbone_frame().to_parquet(path)
    trial = load_elephant_backbone(path).trials[0]
    assert trial.positions_m.shape == (5, 10, 3)
    np.testing.assert_allclose(trial.positions_m[0, :, 0], 0.2 * np.arange(1, 11))
    with pytest.raises(InputError, match="looks like millimetres"):
        elephant_backbone_from_frame(backbone_frame(scale=1000.0))
    with pytest.raises(InputError, match="section must be an integer"):
        elephant_backbone_from_frame(backbone_frame().assign(section=11))
    with pytest.raises(InputError, match="lacks some section"):
        elephant_backbone_from_frame(backbone_frame().iloc[:-1])


def test_noise_spec():
    assert parse_noise(None) == REALISTIC
    assert parse_noise("2").laser_sd_m == pytest.approx(2 * REALISTIC.laser_sd_m)
    assert parse_noise("laser_mm=0.1").laser_sd_m == pytest.approx(1e-4)
    with pytest.raises(InputError, match="unknown key"):
        parse_noise("lazer_mm=1")
