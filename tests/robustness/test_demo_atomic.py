"""``trunklab demo`` is atomic: a failed, interrupted or killed demo leaves the previous demo
output byte for byte as it was; only a run in which every step ran replaces it.

The steps are tiny stand-ins (the real plan takes over a minute); what is tested is the
staging around them, which is the same for any plan.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_checks import snapshot

from trunklab.datagen.demo import pipeline

STAGE_PREFIX = ".trunklab-partial-"


def _writing_step(ctx):
    """Writes a file under a demo folder and records its path, as the real steps do."""
    out = ctx.out_dir / "validation" / "numbers.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"seed": ctx.seed, "path": str(out)}))
    return {"file": str(out)}


def _broken_step(ctx):
    raise RuntimeError("solver diverged")


def _interrupted_step(ctx):
    (ctx.out_dir / "db").mkdir()
    (ctx.out_dir / "db" / "half.parquet").write_bytes(b"PAR1")
    raise KeyboardInterrupt


@pytest.fixture
def earlier_demo(tmp_path, monkeypatch):
    """An output folder holding a complete earlier demo (seed 1) and a user's own file."""
    monkeypatch.setattr(pipeline, "plan", lambda quick: [("write", "writes", _writing_step, ())])
    out = tmp_path / "out"
    assert pipeline.run_demo(out, quick=True, seed=1, progress=False) == 0
    (out / "keep.txt").write_text("a user's file")
    return out


def test_a_committed_run_records_the_final_paths_not_the_stage(earlier_demo):
    recorded = json.loads((earlier_demo / "validation" / "numbers.json").read_text())["path"]
    assert Path(recorded) == earlier_demo / "validation" / "numbers.json"
    summary = json.loads((earlier_demo / "demo.json").read_text())["steps"][0]["summary"]
    assert STAGE_PREFIX not in summary["file"] and Path(summary["file"]).is_file()
    assert not [p for p in earlier_demo.iterdir() if p.name.startswith(STAGE_PREFIX)]


def test_a_failed_step_leaves_the_earlier_demo_and_keeps_its_own_report_beside_it(
        earlier_demo, monkeypatch, capsys):
    before = snapshot(earlier_demo)
    monkeypatch.setattr(pipeline, "plan", lambda quick: [("write", "writes", _writing_step, ()),
                                                         ("broken", "a broken step", _broken_step, ())])
    assert pipeline.run_demo(earlier_demo, quick=True, seed=2, progress=False) == 1
    assert snapshot(earlier_demo) == before
    failed = earlier_demo.with_name("out.failed")
    assert "RuntimeError: solver diverged" in (failed / "report.md").read_text()
    assert json.loads((failed / "validation" / "numbers.json").read_text())["seed"] == 2
    assert "left as it was" in capsys.readouterr().out


def test_an_interrupted_run_leaves_the_earlier_demo_and_no_stage(earlier_demo, monkeypatch):
    before = snapshot(earlier_demo)
    monkeypatch.setattr(pipeline, "plan", lambda quick: [("stop", "interrupted", _interrupted_step, ())])
    with pytest.raises(KeyboardInterrupt):
        pipeline.run_demo(earlier_demo, quick=True, seed=2, progress=False)
    assert snapshot(earlier_demo) == before
    assert sorted(p.name for p in earlier_demo.iterdir() if p.name.startswith(".")) == [".trunklab-demo"]


def test_a_successful_rerun_replaces_every_earlier_output_and_keeps_foreign_files(earlier_demo, monkeypatch):
    (earlier_demo / "sweep_elephant.png").write_bytes(b"an earlier full run's figure")
    assert pipeline.run_demo(earlier_demo, quick=True, seed=3, progress=False) == 0
    assert json.loads((earlier_demo / "validation" / "numbers.json").read_text())["seed"] == 3
    assert not (earlier_demo / "sweep_elephant.png").exists()  # not written again: removed
    assert (earlier_demo / "keep.txt").read_text() == "a user's file"


KILLED_DEMO = """
import sys, time
from pathlib import Path
from trunklab.datagen.demo import pipeline

def slow(ctx):
    (ctx.out_dir / "db").mkdir()
    (ctx.out_dir / "db" / "half.parquet").write_bytes(b"PAR1")
    Path(sys.argv[2]).write_text("started")
    time.sleep(60)
    return {}

pipeline.plan = lambda quick: [("slow", "slow", slow, ())]
pipeline.run_demo(Path(sys.argv[1]), quick=True, progress=False)
"""


def test_a_killed_run_leaves_the_earlier_demo_and_the_next_run_clears_its_stage(earlier_demo, tmp_path):
    before = snapshot(earlier_demo)
    flag = tmp_path / "started"
    proc = subprocess.Popen([sys.executable, "-c", KILLED_DEMO, str(earlier_demo), str(flag)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while not flag.exists():
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()
            time.sleep(0.1)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
        proc.stderr.close()
    stages = [p for p in earlier_demo.iterdir() if p.name.startswith(STAGE_PREFIX)]
    assert len(stages) == 1  # what the killed run wrote is hidden there, nowhere else
    visible = {k: v for k, v in snapshot(earlier_demo).items() if not k.startswith(STAGE_PREFIX)}
    assert visible == before
    # the next run (the fixture's plan is still in place) removes the dead run's stage
    assert pipeline.run_demo(earlier_demo, quick=True, progress=False) == 0
    assert not [p for p in earlier_demo.iterdir() if p.name.startswith(STAGE_PREFIX)]
