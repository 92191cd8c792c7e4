"""Calibration to Table 2 and the checks on the table itself."""

from __future__ import annotations

import pandas as pd
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.human import calibrated_parameters
from trunklab.datagen.human.calibration import calibrate_table
from trunklab.datagen.human.table import SHIPPED_TABLE2, check_row, load_table

# Table 2 of seed 000 as printed (subject, F_max N, d0 mm, K N/m, M kg, ωn Hz, ωd Hz, ε).
PAPER_TABLE2 = [
    ("P1", 90, 20.5, 4604, 15.5, 2.73, 2.02, 0.16),
    ("P1", 100, 24.1, 4270, 14.8, 2.7, 2.58, 0.21),
    ("P1", 120, 29.7, 4140, 12.2, 2.93, 2.76, 0.31),
    ("P2", 90, 18, 4918, 10.17, 3.64, 3.5, 0.28),
    ("P2", 100, 20.62, 4849, 9.5, 3.77, 3.6, 0.3),
    ("P2", 120, 26.5, 4528, 8.6, 3.8, 3.65, 0.34),
]


@pytest.fixture(scope="module")
def report():
    return calibrate_table(SHIPPED_TABLE2)


def test_shipped_csv_is_the_paper_table():
    table = load_table(SHIPPED_TABLE2)
    assert [tuple(r) for r in table.itertuples(index=False)] == [(r[0], *map(float, r[1:])) for r in PAPER_TABLE2]


def test_only_p1_at_90_n_is_inconsistent_and_by_how_much():
    table = load_table(SHIPPED_TABLE2)
    flags = {(r["subject"], r["force_max_N"]): check_row(r) for r in table.to_dict("records")}
    assert [key for key, f in flags.items() if f] == [("P1", 90.0)]
    by_column = {f["column"]: f["rel_difference"] for f in flags["P1", 90.0]}
    assert by_column["wd_Hz"] == pytest.approx(2.02 / (2.73 * (1 - 0.16**2) ** 0.5) - 1, abs=1e-5)
    assert by_column["K_N_per_m"] == pytest.approx(4604 / (90 / 0.0205) - 1, abs=1e-5)


def test_per_load_case_meets_the_paper_errors_on_consistent_rows(report):
    section = report["per_load_case"]
    assert section["n_rows_scored"] == 5
    assert section["max_rel_error_d0"] < 0.06
    assert section["max_rel_error_wn"] < 0.03
    inconsistent = [r for r in section["rows"] if not r["consistent"]]
    assert [(r["subject"], r["force_max_N"]) for r in inconsistent] == [("P1", 90.0)]
    assert inconsistent[0]["simulated"] is None  # flagged, not fitted


def test_per_subject_reports_every_row_with_its_misfit(report):
    section = report["per_subject"]
    assert len(section["rows"]) == 6
    assert all(r["simulated"] is not None for r in section["rows"])
    for row in section["rows"]:
        for key in ("d0_mm", "K", "M", "wn", "wd", "damping_ratio"):
            assert row["rel_error"][key] == pytest.approx(row["simulated"][key] / row["measured"][key] - 1)
    # One linear parameter set cannot follow the measured softening with force: d0/F rises
    # with force in the table, while a linear model's d0/F is constant.
    p2 = [r for r in section["rows"] if r["subject"] == "P2"]
    model_compliance = [r["simulated"]["d0_mm"] / r["force_max_N"] for r in p2]
    assert max(model_compliance) == pytest.approx(min(model_compliance), rel=1e-6)


def test_calibrated_parameters_are_cached_and_physical():
    first = calibrated_parameters("P2")
    assert calibrated_parameters("P2") is first
    assert 0 < first.damping_ratio < 1 and first.stiffness_scale > 0 and first.mass_scale > 0


@pytest.mark.parametrize("missing", ["overshoot_d0_mm", "wn_Hz", "subject"])
def test_table_without_a_column_names_it(tmp_path, missing):
    frame = pd.read_csv(SHIPPED_TABLE2).drop(columns=[missing])
    path = tmp_path / "table.csv"
    frame.to_csv(path, index=False)
    with pytest.raises(InputError, match=missing):
        load_table(path)
