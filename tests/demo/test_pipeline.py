"""The demo's contract: every step reported, exit 0 only if all ran, clear bad-output errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from trunklab.datagen.cli import main
from trunklab.datagen.demo import pipeline
from trunklab.datagen.viz.readback import read_rrd, scalar_values


def _logging_step(ctx):
    from trunklab.datagen.viz.human import log_t8_signals

    t = np.linspace(0.0, 1.0, 11)
    log_t8_signals(ctx.stream, t, 2.0 * t, np.full_like(t, 90.0))
    ctx.artifacts["made"] = True
    return {"n": 11}


def _broken_step(ctx):
    raise RuntimeError("solver diverged")


@pytest.fixture
def tiny_plan(monkeypatch):
    def install(*steps):
        monkeypatch.setattr(pipeline, "plan", lambda quick: list(steps))
    return install


def test_all_steps_ran_is_exit_0_with_report_and_recording(tmp_path, tiny_plan):
    tiny_plan(("signals", "T8 signals", _logging_step, ()))
    assert pipeline.run_demo(tmp_path / "out", quick=True, progress=False) == 0
    report = (tmp_path / "out" / "report.md").read_text()
    assert "every step ran" in report and "| 1 | T8 signals | ok |" in report
    entities = read_rrd(tmp_path / "out" / "demo.rrd")
    np.testing.assert_allclose(scalar_values(entities["/human/signals/t8_displacement_mm"]),
                               2.0 * np.linspace(0.0, 1.0, 11))


def test_a_failed_step_is_reported_its_dependants_skipped_and_exit_nonzero(tmp_path, tiny_plan):
    tiny_plan(("broken", "a broken step", _broken_step, ()),
              ("after", "needs the broken one", _logging_step, ("broken",)),
              ("independent", "runs anyway", _logging_step, ()))
    assert pipeline.run_demo(tmp_path / "out", quick=True, progress=False) == 1
    assert not (tmp_path / "out").exists()  # a failed run is not committed ...
    failed = tmp_path / "out.failed"  # ... its report is kept beside it
    record = json.loads((failed / "demo.json").read_text())
    assert [s["status"] for s in record["steps"]] == ["failed", "skipped", "ok"]
    assert "solver diverged" in record["steps"][0]["error"]
    assert record["ok"] is False
    report = (failed / "report.md").read_text()
    assert "SOME STEPS DID NOT RUN" in report and "RuntimeError: solver diverged" in report
    assert "/human/signals/force_N" in read_rrd(failed / "demo.rrd")  # files still written


def test_unwritable_out_is_exit_2_with_one_line(tmp_path, capsys, tiny_plan):
    tiny_plan(("signals", "T8 signals", _logging_step, ()))
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert main(["demo", "--quick", "--no-progress", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]
    assert main(["demo", "--quick", "--no-progress", "--out", str(blocker)]) == 2


def test_spawn_without_viewer_writes_files_and_exits_2(tmp_path, monkeypatch, tiny_plan):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    tiny_plan(("signals", "T8 signals", _logging_step, ()))
    assert pipeline.run_demo(tmp_path, quick=True, spawn=True, progress=False) == 2
    assert "no viewer can start" in (tmp_path / "report.md").read_text()
    assert "/human/signals/t8_displacement_mm" in read_rrd(tmp_path / "demo.rrd")


def test_rerun_clears_only_its_own_outputs_and_refuses_foreign_folders(tmp_path, tiny_plan):
    tiny_plan(("signals", "T8 signals", _logging_step, ()))
    assert pipeline.run_demo(tmp_path, quick=True, progress=False) == 0
    (tmp_path / "db" / "human").mkdir(parents=True)
    (tmp_path / "keep.txt").write_text("a user's file")
    assert pipeline.run_demo(tmp_path, quick=True, progress=False) == 0
    assert not (tmp_path / "db").exists() and (tmp_path / "keep.txt").exists()
    foreign = tmp_path / "foreign"
    (foreign / "db").mkdir(parents=True)
    assert main(["demo", "--quick", "--no-progress", "--out", str(foreign)]) == 2
