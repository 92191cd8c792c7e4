"""``trunklab surrogate``: bad input is one line on stderr and exit code 2."""

from __future__ import annotations

import json
import shutil

import pytest

from trunklab.datagen.cli import main
from tiny_databases import write_elephant_db, write_human_db


def _run(capsys, *argv):
    code = main(["surrogate", *argv])
    err = capsys.readouterr().err
    return code, err


def _one_line_error(code, err):
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_a_database_of_the_wrong_model(capsys, elephant_db, tmp_path):
    code, err = _run(capsys, "train", "--db", str(elephant_db), "--model", "human-forward",
                     "--out", str(tmp_path / "c"))
    assert "elephant" in _one_line_error(code, err)


def test_a_missing_column(capsys, tmp_path):
    db = write_human_db(tmp_path / "db", n_subjects=20, drop=("wn_Hz",))
    code, err = _run(capsys, "train", "--db", str(db), "--model", "human-forward", "--out", str(tmp_path / "c"))
    assert "wn_Hz" in _one_line_error(code, err)


def test_an_empty_split(capsys, tmp_path):
    db = write_elephant_db(tmp_path / "db", n_trunks=2)
    code, err = _run(capsys, "train", "--db", str(db), "--model", "elephant-forward", "--out", str(tmp_path / "c"))
    assert "empty" in _one_line_error(code, err)


def test_a_database_of_another_schema_version(capsys, tmp_path):
    db = write_elephant_db(tmp_path / "db", n_trunks=20, schema_version="1")
    code, err = _run(capsys, "train", "--db", str(db), "--model", "elephant-forward", "--out", str(tmp_path / "c"))
    assert "schema_version" in _one_line_error(code, err)


def test_a_checkpoint_of_another_schema_version(capsys, human_forward_ckpt, human_db, tmp_path):
    ckpt = tmp_path / "old"
    shutil.copytree(human_forward_ckpt, ckpt)
    config = json.loads((ckpt / "config.json").read_text())
    config["database"]["schema_version"] = "1"  # the unsigned-curvature schema
    (ckpt / "config.json").write_text(json.dumps(config))
    code, err = _run(capsys, "eval", "--ckpt", str(ckpt), "--db", str(human_db), "--json", str(tmp_path / "o.json"))
    assert "schema_version" in _one_line_error(code, err)


def test_eval_on_a_database_of_the_other_model(capsys, human_forward_ckpt, elephant_db, tmp_path):
    code, err = _run(capsys, "eval", "--ckpt", str(human_forward_ckpt), "--db", str(elephant_db),
                     "--json", str(tmp_path / "o.json"))
    assert "elephant" in _one_line_error(code, err)


def test_not_a_checkpoint(capsys, human_db, tmp_path):
    code, err = _run(capsys, "eval", "--ckpt", str(tmp_path), "--db", str(human_db), "--json", str(tmp_path / "o.json"))
    assert "not a checkpoint" in _one_line_error(code, err)


@pytest.mark.parametrize("epochs", ["0", "-3"])
def test_a_bad_epoch_count(capsys, human_db, tmp_path, epochs):
    code, err = _run(capsys, "train", "--db", str(human_db), "--model", "human-forward",
                     "--out", str(tmp_path / "c"), "--epochs", epochs)
    assert "--epochs" in _one_line_error(code, err)


def test_train_writes_its_metrics_and_checkpoint(capsys, human_db, tmp_path):
    out = tmp_path / "metrics.json"
    code = main(["surrogate", "train", "--db", str(human_db), "--model", "human-inverse",
                 "--out", str(tmp_path / "ckpt"), "--epochs", "3", "--seed", "1",
                 "--json", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    metrics = json.loads(out.read_text())
    assert metrics["epochs_run"] == 3 and "stiffness_scale_rel" in metrics["heldout"]
    assert (tmp_path / "ckpt" / "weights.pt").is_file()
