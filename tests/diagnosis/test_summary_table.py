"""``trunklab diagnose human`` on a summary table: the shipped Table 2's rows of one subject
go through the command, and the report says what the table can and cannot decide."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from trunklab.datagen.cli import main
from trunklab.datagen.human.table import SHIPPED_TABLE2
from trunklab.datagen.viz.readback import read_rrd, scalar_values


def test_table2_rows_are_diagnosed_in_sample_and_nothing_is_decided(tmp_path):
    table = pd.read_csv(SHIPPED_TABLE2)
    # P1's rows: 100 and 120 N are fitted, 90 N contradicts itself (one subject keeps it short).
    p1 = table[table["subject"] == "P1"]
    path = tmp_path / "p1_table.csv"
    p1.to_csv(path, index=False)
    assert main(["diagnose", "human", "--measurements", str(path), "--out", str(tmp_path / "d"),
                 "--no-progress"]) == 0
    report = json.loads((tmp_path / "d" / "report.json").read_text())
    assert report["model"] == "human" and report["measurement_kind"] == "summary_table"
    assert report["missing_effect"] is None and report["with_effect"] is None
    assert report["baseline"]["heldout_error"] is None  # nothing is held out of two rows
    assert report["baseline"]["fit_units"] == ["P1 100 N", "P1 120 N"]
    assert any("P1 at 90 N is not fitted" in w for w in report["warnings"])
    assert 0.0 < report["baseline"]["error"] < 0.2
    ranking = report["ranking"]
    assert sorted(r["effect"] for r in ranking) == ["coulomb_friction", "dahl_friction", "quadratic_damping",
                                                         "stiffness_softening", "strain_stiffening"]
    drops = [r["chi2_drop_in_sample"] for r in ranking]
    assert drops == sorted(drops, reverse=True)  # one added strength each: dAICc orders as the drop
    assert all(not r["accepted"] and r["rejected_because"] for r in ranking)
    # The table's rows against the linear model, read back from the recording.
    entities = read_rrd(tmp_path / "d" / "diagnosis.rrd")
    compliance = scalar_values(entities["/diagnosis/human_table/P1/compliance_mm_per_N/table"])
    fitted = p1[p1["force_max_N"] != 90.0]
    np.testing.assert_allclose(compliance, fitted["overshoot_d0_mm"] / fitted["force_max_N"], rtol=1e-6)
    assert (tmp_path / "d" / "table_fit.png").stat().st_size > 0
    assert "nothing can be held out" in (tmp_path / "d" / "report.md").read_text()
