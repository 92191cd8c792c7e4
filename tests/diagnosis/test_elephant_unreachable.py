"""Data that are not ours: a trial whose start posture the rod model cannot reach is left out and
named, and a file left with too few trials is refused with one line (exit 2), never a traceback."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.diagnosis import elephant_loop
from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.elephant_backbone import elephant_backbone_from_frame


def _backbone_frame(n_trials=4, n_t=30) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = []
    for k in range(n_trials):
        t = np.arange(n_t) / 100.0
        for i, ti in enumerate(t):
            for s in range(10):
                rows.append((f"T{k + 1:02d}", "B", ti, s + 1, 0.01 * i / n_t * s, 0.0, -0.2 * s + rng.normal(0, 1e-3)))
    return pd.DataFrame(rows, columns=["trial", "movement_class", "t_s", "section", "x_m", "y_m", "z_m"])


def _fake_diagnosis(monkeypatch, unreachable: set[str]):
    seen = []

    def fake(family, add, progress):
        names = [t.name for t in family.trials]
        seen.append(names)
        bad = [n for n in names if n in unreachable]
        if bad:
            raise elephant_loop.UnreachableStart(bad)
        return {"model": "elephant", "missing_effect": None, "baseline": {}, "ranking": [], "with_effect": None}

    monkeypatch.setattr(elephant_loop, "run_diagnosis", fake)
    return seen


def test_an_unreachable_trial_is_left_out_and_named(monkeypatch):
    seen = _fake_diagnosis(monkeypatch, {"T02"})
    report = elephant_loop.run_elephant_loop(elephant_backbone_from_frame(_backbone_frame()), progress=False,
                                             workers=1)
    assert seen == [["T01", "T02", "T03", "T04"], ["T01", "T03", "T04"]]
    assert [u["trial"] for u in report["unreachable_trials"]] == ["T02"]
    assert any("T02" in w and "static" in w for w in report["warnings"])


def test_too_few_reachable_trials_is_an_input_error_naming_them(monkeypatch):
    _fake_diagnosis(monkeypatch, {"T01", "T03"})
    with pytest.raises(InputError, match=r"T01, T03.*static equilibrium"):
        elephant_loop.run_elephant_loop(elephant_backbone_from_frame(_backbone_frame()), progress=False, workers=1)


def test_the_command_refuses_with_one_line_and_exit_2(monkeypatch, tmp_path, capsys):
    from trunklab.datagen.cli import main

    _fake_diagnosis(monkeypatch, {"T01", "T02"})
    path = tmp_path / "b.csv"
    _backbone_frame().to_csv(path, index=False)
    code = main(["diagnose", "elephant", "--measurements", str(path), "--out", str(tmp_path / "d"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "T01, T02" in err[0]


def test_a_baseline_that_is_not_a_calibration_is_refused(tmp_path, capsys):
    from trunklab.datagen.cli import main

    path, cal = tmp_path / "b.csv", tmp_path / "cal.json"
    _backbone_frame().to_csv(path, index=False)
    cal.write_text('{"kind": "other"}')
    code = main(["diagnose", "elephant", "--measurements", str(path), "--out", str(tmp_path / "d"),
                 "--baseline", str(cal), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "calibrate elephant" in err[0]
