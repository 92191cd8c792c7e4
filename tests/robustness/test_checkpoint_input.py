"""A checkpoint is an input: evaluation writes only where ``--json`` points, a read-only
checkpoint evaluates, a failed training leaves the previous checkpoint as it was, and every
malformed checkpoint (encoding, structure, shapes, NaN weights, truncation) is one line on
stderr with exit code 2, no traceback, and no output written."""

from __future__ import annotations

import json
import shutil
import stat
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(TESTS / "surrogates")]

from tiny_databases import HumanFixturePhysics, write_human_db  # noqa: E402

from cli_checks import one_line_error, snapshot  # noqa: E402
from trunklab.datagen.cli import main  # noqa: E402


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    from trunklab.surrogates import train_surrogate

    root = tmp_path_factory.mktemp("ckpt")
    db = write_human_db(root / "db", n_subjects=30)
    ckpt = root / "ckpt"
    train_surrogate(db, "human-forward", ckpt, epochs=2, seed=0, progress=False)
    return db, ckpt


@pytest.fixture
def fixture_physics(monkeypatch):
    """The fixture database was not made by a sweep: its closed form stands in for the physics."""
    import trunklab.surrogates.physics as physics

    monkeypatch.setattr(physics, "SweepPhysics", lambda db: HumanFixturePhysics())


def _read_only(root: Path) -> None:
    for path in [root, *root.rglob("*")]:
        mode = path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)
        path.chmod(mode)


def test_eval_writes_only_its_json_and_plot_and_reads_a_read_only_checkpoint(
        trained, tmp_path, capsys, fixture_physics):
    db, ckpt = trained
    ro = shutil.copytree(ckpt, tmp_path / "ro_ckpt")
    _read_only(ro)
    before = snapshot(ro)
    try:
        code = main(["surrogate", "eval", "--ckpt", str(ro), "--db", str(db),
                     "--json", str(tmp_path / "out" / "eval.json")])
        assert code == 0, capsys.readouterr().err
        assert snapshot(ro) == before
        assert sorted(p.name for p in ro.iterdir()) == ["config.json", "metrics.json", "weights.pt"]
    finally:
        for path in [ro, *ro.rglob("*")]:
            path.chmod(path.stat().st_mode | stat.S_IWUSR)
    result = json.loads((tmp_path / "out" / "eval.json").read_text())
    assert result["database"]["matches_checkpoint"] is True
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["eval.json", "eval.png"]


def test_a_failed_eval_leaves_checkpoint_and_previous_json_unchanged(trained, tmp_path, capsys):
    db, ckpt = trained
    before = snapshot(ckpt)
    (tmp_path / "eval.json").write_text("previous")
    other = write_human_db(tmp_path / "elephantish", n_subjects=20, drop=("d0_mm",))
    code = main(["surrogate", "eval", "--ckpt", str(ckpt), "--db", str(other),
                 "--json", str(tmp_path / "eval.json")])
    assert "d0_mm" in one_line_error(code, capsys.readouterr().err)
    assert snapshot(ckpt) == before
    assert (tmp_path / "eval.json").read_text() == "previous"
    assert not (tmp_path / "eval.png").exists()


def _rewrite_config(ckpt: Path, edit) -> None:
    config = json.loads((ckpt / "config.json").read_text())
    (ckpt / "config.json").write_text(json.dumps(edit(config)))


def _rewrite_weights(ckpt: Path, edit) -> None:
    import torch

    tensors = torch.load(ckpt / "weights.pt", weights_only=True)
    torch.save(edit(tensors), ckpt / "weights.pt")


def _nan_weight(tensors):
    first = next(iter(tensors["state_dict"]))
    tensors["state_dict"][first][0] = float("nan")
    return tensors


def _wrong_shape(tensors):
    import torch

    first = next(iter(tensors["state_dict"]))
    tensors["state_dict"][first] = torch.zeros(3, 2)
    return tensors


MALFORMED = {
    "config_not_utf8": (lambda c: (c / "config.json").write_bytes(b"\xff\xfe{\x00 \xc3"), "UTF-8"),
    "config_a_json_array": (lambda c: (c / "config.json").write_text("[1, 2, 3]"), "not an object"),
    "config_truncated": (lambda c: (c / "config.json").write_text((c / "config.json").read_text()[:50]),
                         "not valid JSON"),
    "config_without_spec": (lambda c: _rewrite_config(c, lambda d: {k: v for k, v in d.items() if k != "spec"}),
                            "spec"),
    "spec_of_wrong_types": (lambda c: _rewrite_config(c, lambda d: {**d, "spec": {**d["spec"], "inputs": 7}}),
                            "spec"),
    "absurd_hidden_width": (lambda c: _rewrite_config(c, lambda d: {**d, "spec": {**d["spec"], "hidden": [10**9]}}),
                            "hidden"),
    "weights_without_state_dict": (lambda c: _rewrite_weights(c, lambda t: {k: v for k, v in t.items()
                                                                             if k != "state_dict"}), "state_dict"),
    "weights_of_wrong_shape": (lambda c: _rewrite_weights(c, _wrong_shape), "does not fit"),
    "nan_weights": (lambda c: _rewrite_weights(c, _nan_weight), "NaN"),
    "weights_truncated": (lambda c: (c / "weights.pt").write_bytes((c / "weights.pt").read_bytes()[:300]),
                          "weights.pt"),
    "weights_a_list": (lambda c: _rewrite_weights(c, lambda t: list(t)), "not a dict"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_a_malformed_checkpoint_is_one_line(trained, tmp_path, capsys, case):
    db, ckpt = trained
    bad = shutil.copytree(ckpt, tmp_path / "bad")
    damage, words = MALFORMED[case]
    damage(bad)
    before = snapshot(bad)
    code = main(["surrogate", "eval", "--ckpt", str(bad), "--db", str(db),
                 "--json", str(tmp_path / "eval.json")])
    assert words in one_line_error(code, capsys.readouterr().err)
    assert snapshot(bad) == before and not (tmp_path / "eval.json").exists()


def test_train_preflights_its_outputs_before_any_work(trained, tmp_path, capsys):
    db, _ = trained
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    cases = [
        (["--out", str(tmp_path / "a_file")], "expected a folder"),
        (["--out", str(tmp_path / "a_file" / "ckpt")], "is a file"),
        (["--out", str(tmp_path / "foreign")], "holds no checkpoint"),
        (["--out", str(tmp_path / "ok"), "--json", str(tmp_path)], "is a folder"),
        (["--out", str(tmp_path / "ok"), "--seed", "-1"], "--seed"),
    ]
    before = snapshot(tmp_path)
    for extra, words in cases:
        code = main(["surrogate", "train", "--db", str(db), "--model", "human-forward",
                     "--epochs", "1", "--quiet", *extra])
        assert words in one_line_error(code, capsys.readouterr().err), extra
    assert snapshot(tmp_path) == before and not (tmp_path / "ok").exists()


def test_an_unwritable_output_is_refused_before_any_work(trained, tmp_path, capsys):
    db, ckpt = trained
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)  # no write bit: refused even for root, who may write anyway
    code = main(["surrogate", "eval", "--ckpt", str(ckpt), "--db", str(db),
                 "--json", str(locked / "eval.json")])
    assert "read-only" in one_line_error(code, capsys.readouterr().err)
    code = main(["surrogate", "train", "--db", str(db), "--model", "human-forward",
                 "--out", str(locked / "ckpt"), "--quiet"])
    assert "read-only" in one_line_error(code, capsys.readouterr().err)
    assert list(locked.iterdir()) == []


def test_a_failed_training_leaves_the_previous_checkpoint_byte_identical(trained, tmp_path, capsys):
    db, ckpt = trained
    previous = shutil.copytree(ckpt, tmp_path / "ckpt")
    before = snapshot(previous)
    broken = write_human_db(tmp_path / "broken", n_subjects=20, drop=("wn_Hz",))
    code = main(["surrogate", "train", "--db", str(broken), "--model", "human-forward",
                 "--out", str(previous), "--epochs", "1", "--quiet"])
    assert "wn_Hz" in one_line_error(code, capsys.readouterr().err)
    assert snapshot(previous) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken", "ckpt"]  # no staging left


def test_a_full_disk_while_saving_leaves_the_previous_checkpoint(trained, tmp_path, capsys, monkeypatch):
    import errno

    import torch

    db, ckpt = trained
    previous = shutil.copytree(ckpt, tmp_path / "ckpt")
    before = snapshot(previous)

    def disk_full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", disk_full)
    code = main(["surrogate", "train", "--db", str(db), "--model", "human-forward",
                 "--out", str(previous), "--epochs", "1", "--quiet"])
    assert "disk is full" in one_line_error(code, capsys.readouterr().err)
    assert snapshot(previous) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]  # no staging folder left
