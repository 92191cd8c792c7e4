"""End to end: synth -> diagnose through the CLI, the report contract, the truth file unread."""

from __future__ import annotations

import builtins
import io
import json
import os
from pathlib import Path

import pytest

from trunklab.datagen.cli import main
from trunklab.datagen.diagnosis.run import diagnose
from trunklab.datagen.measurements.synthesize import truth_path


def test_diagnosis_never_opens_the_truth_file(synth_human, tmp_path, monkeypatch):
    measurements = synth_human("quadratic_damping=300", seed=3)
    truth = truth_path(measurements)
    assert json.loads(truth.read_text())["hidden_effect"] == "quadratic_damping"
    truth.write_text("not json: any reader of this file would fail")
    opened = []
    real_open, real_io_open, real_os_open = builtins.open, io.open, os.open

    def spy(opener):
        def wrapped(file, *args, **kwargs):
            opened.append(str(file))
            if str(file).endswith(".truth.json"):
                raise AssertionError(f"the diagnosis opened {file}")
            return opener(file, *args, **kwargs)
        return wrapped

    monkeypatch.setattr(builtins, "open", spy(real_open))
    monkeypatch.setattr(io, "open", spy(real_io_open))
    monkeypatch.setattr(os, "open", spy(real_os_open))
    report = diagnose("human", measurements, tmp_path / "out", progress=False)
    monkeypatch.undo()
    assert not [p for p in opened if p.endswith(".truth.json")]
    assert report["missing_effect"] == "quadratic_damping"
    # The report.json contract (docs/diagnosis.md, "report.json").
    written = json.loads((tmp_path / "out" / "report.json").read_text())
    assert written["model"] == "human"
    assert {"error", "heldout_error"} <= set(written["baseline"])
    assert all({"effect", "score"} <= set(r) for r in written["ranking"])
    assert {"effect", "strength", "ci95", "error", "heldout_error"} <= set(written["with_effect"])
    for name in ("report.md", "signals.png", "residual_map.png", "diagnosis.rrd"):
        assert (tmp_path / "out" / name).stat().st_size > 0


def test_cli_diagnose_with_add_on_null_data(synth_human, tmp_path, capsys):
    path = synth_human("none", seed=5, name="null.csv")
    code = main(["diagnose", "human", "--measurements", str(path), "--out", str(tmp_path / "o"),
                 "--add", "coulomb_friction", "--no-progress"])
    assert code == 0
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["missing_effect"] is None
    assert report["with_effect"]["effect"] == "coulomb_friction"
    assert report["with_effect"]["added_by_user"] is True
    # "None" comes with what these data could have shown: the leading candidate's
    # detectable strength, above what was fitted (nothing is there to fit).
    lead = report["ranking"][0]
    assert lead["detectable_strength"] > abs(lead["strength"])
    assert f"could detect about {lead['detectable_strength']:.3g}" in capsys.readouterr().out
    assert "What these data can show" in (tmp_path / "o" / "report.md").read_text()


@pytest.mark.parametrize("argv, message", [
    (["synth", "human", "--hidden", "no_such_effect=0.1", "--seed", "1", "--out", "{tmp}/m.csv"],
     "unknown effect"),
    (["synth", "human", "--hidden", "stiffness_softening=lots", "--seed", "1", "--out", "{tmp}/m.csv"],
     "not a number"),
    (["synth", "human", "--hidden", "none", "--noise", "lazer_mm=1", "--seed", "1", "--out",
      "{tmp}/m.csv"], "unknown key"),
    (["diagnose", "human", "--measurements", "{tmp}/absent.csv", "--out", "{tmp}/o"], "no such file"),
    (["diagnose", "human", "--measurements", "{tmp}/bad.csv", "--out", "{tmp}/o"], "missing column"),
    (["diagnose", "human", "--measurements", "{tmp}/bad.csv", "--out", "{tmp}/o", "--add", "warp"],
     "unknown effect"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, message):
    Path(tmp_path / "bad.csv").write_text("subject,trial,t_s\nP1,a,0\n")
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert message in err and len(err.splitlines()) == 1
