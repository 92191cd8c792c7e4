"""Outputs appear whole or not at all (datagen/atomic_output.py), and output paths are checked
before any work: a failed command leaves the previous output byte for byte."""

from __future__ import annotations

import hashlib
import json
import os
import stat
from pathlib import Path

import pandas as pd
import pytest

from trunklab.datagen import atomic_output
from trunklab.datagen.atomic_output import (
    atomic_file,
    check_output_dir,
    check_output_file,
    staged_dir,
    write_text_atomic,
)
from trunklab.datagen.errors import InputError


def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*"))}


@pytest.fixture
def earlier(tmp_path) -> Path:
    out = tmp_path / "diag"
    out.mkdir()
    (out / "report.json").write_text('{"earlier": 1}')
    (out / "report.md").write_text("# earlier\n")
    (out / "error_steps.png").write_bytes(b"earlier plot")
    (out / "notes.txt").write_text("the user's own file")
    return out


def test_a_failing_stage_leaves_the_folder_as_it_was(earlier):
    before = _tree(earlier.parent)
    with pytest.raises(RuntimeError), staged_dir(earlier, owned=("report.json", "report.md")) as stage:
        (stage / "report.json").write_text('{"new": 1}')
        raise RuntimeError("the writer failed half-way")
    assert _tree(earlier.parent) == before


def test_a_successful_stage_replaces_owned_files_and_keeps_foreign_ones(earlier):
    owned = ("report.json", "report.md", "error_steps.png")
    with staged_dir(earlier, owned=owned) as stage:
        (stage / "report.json").write_text('{"new": 1}')
        (stage / "report.md").write_text("# new\n")
        (stage / "sub").mkdir()
        (stage / "sub" / "x.bin").write_bytes(b"x")
    names = sorted(p.name for p in earlier.iterdir())
    # error_steps.png belonged to the earlier run and was not written again: gone, not mixed in.
    assert names == ["notes.txt", "report.json", "report.md", "sub"]
    assert json.loads((earlier / "report.json").read_text()) == {"new": 1}
    assert (earlier / "notes.txt").read_text() == "the user's own file"
    assert (earlier / "sub" / "x.bin").read_bytes() == b"x"
    # A second run replaces the folder entry too.
    with staged_dir(earlier, owned=owned) as stage:
        (stage / "sub").mkdir()
    assert not (earlier / "sub" / "x.bin").exists()


def test_a_killed_runs_stage_is_removed_by_the_next_run(earlier):
    import subprocess
    import sys

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    stale = earlier / f"{atomic_output._STAGE_PREFIX}{dead}-abc"
    stale.mkdir()
    (stale / "diagnosis.rrd").write_bytes(b"half a recording")
    live = earlier / f"{atomic_output._STAGE_PREFIX}{os.getpid()}-xyz"  # a run still going
    live.mkdir()
    with staged_dir(earlier) as stage:
        (stage / "report.md").write_text("# new\n")
    assert not stale.exists() and live.exists()
    assert not [p for p in earlier.iterdir() if p.name.startswith(".") and p != live]


def test_a_full_disk_is_one_line_and_keeps_the_earlier_output(earlier):
    import errno

    before = _tree(earlier.parent)
    with pytest.raises(InputError, match="No space left on device"), staged_dir(earlier) as stage:
        (stage / "report.json").write_text("{}")
        raise OSError(errno.ENOSPC, "No space left on device")
    with pytest.raises(InputError, match="unchanged"), atomic_file(earlier / "report.json"):
        raise OSError(errno.ENOSPC, "No space left on device")
    assert _tree(earlier.parent) == before


def test_a_failed_first_run_leaves_no_folder(tmp_path):
    with pytest.raises(KeyError), staged_dir(tmp_path / "new" / "diag") as stage:
        (stage / "report.json").write_text("{}")
        raise KeyError("_curves")
    assert not (tmp_path / "new" / "diag").exists()


def test_atomic_file_keeps_the_old_bytes_on_failure_and_a_normal_mode(tmp_path):
    target = tmp_path / "cal.json"
    target.write_text("old")
    with pytest.raises(ValueError), atomic_file(target) as tmp:
        tmp.write_text("half")
        raise ValueError
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal.json"]
    write_text_atomic(target, "new")
    assert target.read_text() == "new"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


@pytest.mark.parametrize("make, path, message", [
    (lambda r: (r / "d").mkdir(), "d", "is a folder"),
    (lambda r: (r / "f").write_text(""), "f/x.json", "is a file"),
    (lambda r: ((r / "ro.json").write_text(""), os.chmod(r / "ro.json", 0o444)), "ro.json", "read-only"),
    (lambda r: ((r / "rod").mkdir(), os.chmod(r / "rod", 0o555)), "rod/x.json", "read-only"),
    (lambda r: (r / "exists.json").write_text(""), "exists.json", "--force"),
])
def test_check_output_file(tmp_path, make, path, message):
    make(tmp_path)
    try:
        with pytest.raises(InputError, match=message):
            check_output_file(tmp_path / path, overwrite=message != "--force")
    finally:
        for p in tmp_path.iterdir():
            os.chmod(p, 0o755)


def test_check_output_dir(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(InputError, match="is a file"):
        check_output_dir(tmp_path / "f")
    with pytest.raises(InputError, match="is a file"):
        check_output_dir(tmp_path / "f" / "deeper")
    assert check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"


def test_a_diagnosis_that_fails_while_writing_leaves_the_old_report(tmp_path, earlier, monkeypatch):
    """The writer fails after report.json (a result without its curves): before the fix this
    left a new report.json beside the old report.md."""
    from trunklab.datagen.diagnosis import run

    result = {"model": "human", "baseline": {"error": 0.1, "heldout_error": 0.1}, "ranking": [],
              "missing_effect": None, "with_effect": None}

    class Family:
        @staticmethod
        def resolve(field):
            return lambda data, add=None, progress=True: dict(result)

    monkeypatch.setattr(run, "family", lambda model: Family)
    monkeypatch.setattr(run, "build_adapter", lambda model, path: (None, []))
    before = _tree(earlier.parent)
    with pytest.raises(KeyError, match="_curves"):
        run.diagnose("human", tmp_path / "m.csv", earlier)
    assert _tree(earlier.parent) == before


def test_synth_writes_both_files_or_neither(tmp_path, monkeypatch):
    import importlib

    synth = importlib.import_module("trunklab.datagen.measurements.synthesize")

    out = tmp_path / "m.csv"
    out.write_text("old measurements")
    synth.truth_path(out).write_text("old truth")
    frame = pd.DataFrame({"t_s": [0.0, 0.1]})

    class Family:
        @staticmethod
        def resolve(field):  # a truth that JSON cannot hold fails after the frame is written
            return lambda effect, noise, seed, **options: (frame, {"strength": object()})

    monkeypatch.setattr(synth, "family", lambda model: Family)
    with pytest.raises(TypeError):
        synth.synthesize("human", "none", None, 1, out)
    assert out.read_text() == "old measurements"
    assert synth.truth_path(out).read_text() == "old truth"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.csv", "m.truth.json"]
    with pytest.raises(InputError, match="--seed"):
        synth.synthesize("human", "none", None, -1, out)


def test_the_stage_is_hidden_and_named_for_the_kit():
    # A stage a killed run leaves behind must not look like an output.
    assert atomic_output._STAGE_PREFIX.startswith(".")
