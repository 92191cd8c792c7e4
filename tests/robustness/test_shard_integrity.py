"""Verified data: every shard is in the ledger as it is written, ``--resume`` certifies only
what it verified, and training and evaluation refuse a database that differs from its card.

Corruptions: 200 flipped bytes in a shard, a shard copied in from a sweep with another seed
(with and without its ledger line), a truncated shard, a text file named part-*.parquet, a
shard renamed but killed before its ledger line, a full disk. Hashes in the assertions are
computed here with hashlib, independently of the ledger code.
"""

from __future__ import annotations

import errno
import hashlib
import json
import shutil
import sys
import textwrap
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(TESTS / "sweeps"), str(TESTS / "surrogates")]

from sweep_toy_adapter import ToyAdapter  # noqa: E402
from tiny_databases import write_human_db  # noqa: E402

from cli_checks import one_line_error, snapshot  # noqa: E402
from trunklab.datagen.cli import main  # noqa: E402
from trunklab.datagen.errors import InputError  # noqa: E402
from trunklab.datagen.io import content_sha256, read_table, verify_database  # noqa: E402
from trunklab.datagen.io.shards import shard_path  # noqa: E402
from trunklab.sweeps.runner import run_sweep  # noqa: E402

TOY = """
[sweep]
model = "human"
n_samples = 20
seed = {seed}
shard_size = 4
[parameters.stiffness_N_per_m]
dist = "lognormal"
median = 4000.0
sigma = 0.2
[parameters.damping_ratio]
dist = "uniform"
lo = 0.1
hi = 0.4
[task]
force_levels_N = [90.0, 120.0]
"""


def toy_definition(folder: Path, seed: int = 3) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "toy.toml"
    path.write_text(textwrap.dedent(TOY.format(seed=seed)))
    return path


def run(defn, out, **kw):
    return run_sweep(defn, out, progress=False, adapter=ToyAdapter(), **kw)


def flip_bytes(path: Path, n: int = 200) -> None:
    data = bytearray(path.read_bytes())
    start = len(data) // 3
    for i in range(start, start + n):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """A finished toy sweep and the same sweep with another seed (the source of a foreign
    shard), each with its reference content hash."""
    root = tmp_path_factory.mktemp("sweeps")
    ours = run(toy_definition(root / "a", seed=3), root / "a" / "db")
    other = run(toy_definition(root / "b", seed=4), root / "b" / "db")
    return {"ours": ours, "other": other, "defn": root / "a" / "toy.toml",
            "hash": content_sha256(ours)}


def test_every_shard_is_recorded_and_the_card_binds_the_ledger(sweeps):
    db = sweeps["ours"]
    lines = (db / "ledger.jsonl").read_text().splitlines()
    entries = [json.loads(line) for line in lines]
    assert [e["shard"] for e in entries] == list(range(5))
    definition_sha = hashlib.sha256(sweeps["defn"].read_bytes()).hexdigest()
    for entry in entries:
        shard = db / entry["file"]
        assert entry["sha256"] == hashlib.sha256(shard.read_bytes()).hexdigest()
        assert entry["bytes"] == shard.stat().st_size and entry["n_rows"] == 8
        assert entry["definition_sha256"] == definition_sha and entry["seed"] == 3
    stats = json.loads((db / "stats.json").read_text())
    assert stats["ledger_sha256"] == hashlib.sha256((db / "ledger.jsonl").read_bytes()).hexdigest()
    verify_database(db)


def test_page_checksums_are_written_and_a_flipped_page_is_refused_on_read(sweeps, tmp_path):
    import pyarrow.parquet as pq

    db = shutil.copytree(sweeps["ours"], tmp_path / "db")
    # the writer's CRC is in every data page header; pyarrow checks it on request
    pq.read_table(shard_path(db, 2), page_checksum_verification=True)
    flip_bytes(shard_path(db, 2))
    with pytest.raises(InputError, match="part-00002.parquet"):
        read_table(db)


def _corrupt(kind: str, db: Path, other: Path) -> None:
    target = shard_path(db, 1)
    if kind == "flipped":
        flip_bytes(target)
    elif kind == "foreign":
        shutil.copyfile(shard_path(other, 1), target)
    elif kind == "foreign_with_its_ledger_line":
        shutil.copyfile(shard_path(other, 1), target)
        theirs = [line for line in (other / "ledger.jsonl").read_text().splitlines()
                  if json.loads(line)["shard"] == 1]
        with open(db / "ledger.jsonl", "a") as handle:
            handle.write(theirs[0] + "\n")
    elif kind == "truncated":
        target.write_bytes(target.read_bytes()[: target.stat().st_size // 2])
    elif kind == "text":
        target.write_text("this is not a Parquet file\n")
    elif kind == "killed_before_its_ledger_line":
        lines = (db / "ledger.jsonl").read_text().splitlines()
        kept = [line for line in lines if json.loads(line)["shard"] != 1]
        (db / "ledger.jsonl").write_text("\n".join(kept) + "\n" + lines[1][:40])  # a torn line
    (db / "stats.json").unlink()  # the sweep was interrupted before its card


RESUME_CASES = ["flipped", "foreign", "foreign_with_its_ledger_line", "truncated", "text",
                "killed_before_its_ledger_line"]


@pytest.mark.parametrize("kind", RESUME_CASES)
def test_resume_recomputes_a_shard_it_cannot_verify_and_names_it(sweeps, tmp_path, capsys, kind):
    db = shutil.copytree(sweeps["ours"], tmp_path / "db")
    _corrupt(kind, db, sweeps["other"])
    others = {k: v for k, v in snapshot(db / "data").items() if k != "part-00001.parquet"}
    run(sweeps["defn"], db, resume=True)
    notices = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(notices) == 1 and "data/part-00001.parquet" in notices[0], notices
    assert "recomputing" in notices[0]
    assert content_sha256(db) == sweeps["hash"]
    assert {k: v for k, v in snapshot(db / "data").items() if k != "part-00001.parquet"} == others
    verify_database(db)


def test_resume_of_an_intact_sweep_recomputes_nothing(sweeps, tmp_path, capsys):
    db = shutil.copytree(sweeps["ours"], tmp_path / "db")
    before = snapshot(db / "data")
    run(sweeps["defn"], db, resume=True)
    assert capsys.readouterr().err.strip() == ""
    assert snapshot(db / "data") == before


def test_a_stray_parquet_file_is_refused_by_name_and_nothing_changes(sweeps, tmp_path):
    db = shutil.copytree(sweeps["ours"], tmp_path / "db")
    (db / "data" / "part-00099.parquet").write_text("notes, not data\n")
    before = snapshot(db)
    with pytest.raises(InputError, match="part-00099.parquet"):
        run(sweeps["defn"], db, resume=True)
    assert snapshot(db) == before


def test_a_full_disk_is_one_error_and_the_written_shards_stay_whole(sweeps, tmp_path, monkeypatch):
    import trunklab.sweeps.runner as runner

    real_write, calls = runner.write_shard, []

    def write_until_full(table, path):
        calls.append(path)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(table, path)

    monkeypatch.setattr(runner, "write_shard", write_until_full)
    out = tmp_path / "db"
    with pytest.raises(InputError, match="disk is full.*2 of 5 shards"):
        run(sweeps["defn"], out)
    assert not list(out.rglob(".*.tmp"))
    entries = [json.loads(line) for line in (out / "ledger.jsonl").read_text().splitlines()]
    assert len(entries) == 2
    for entry in entries:
        assert hashlib.sha256((out / entry["file"]).read_bytes()).hexdigest() == entry["sha256"]
    monkeypatch.setattr(runner, "write_shard", real_write)
    run(sweeps["defn"], out, resume=True)
    assert content_sha256(out) == sweeps["hash"]


# -- training and evaluation verify the database against its card ---------------------------

@pytest.fixture(scope="module")
def fixture_dbs(tmp_path_factory):
    root = tmp_path_factory.mktemp("fixture")
    ours = write_human_db(root / "ours", n_subjects=30, seed=0)
    other = write_human_db(root / "other", n_subjects=30, seed=1)
    from trunklab.surrogates import train_surrogate

    ckpt = root / "ckpt"
    train_surrogate(ours, "human-forward", ckpt, epochs=2, seed=0, progress=False)
    return {"ours": ours, "other": other, "ckpt": ckpt}


def _damage(kind: str, db: Path, other: Path) -> str:
    """Damage ``db``; return the name the refusal must contain."""
    shard = db / "data" / "part-00001.parquet"
    if kind == "flipped":
        flip_bytes(shard)
    elif kind == "foreign":
        shutil.copyfile(other / "data" / "part-00001.parquet", shard)
    elif kind == "truncated":
        shard.write_bytes(shard.read_bytes()[:1000])
    elif kind == "text_named_parquet":
        (db / "data" / "part-00003.parquet").write_text("hello\n")
        return "part-00003.parquet"
    elif kind == "missing_shard":
        shard.unlink()
    elif kind == "no_ledger":
        (db / "ledger.jsonl").unlink()
        return "ledger.jsonl"
    elif kind == "card_of_another_ledger":
        stats = json.loads((db / "stats.json").read_text())
        stats["ledger_sha256"] = "0" * 64
        (db / "stats.json").write_text(json.dumps(stats))
        return "stats.json"
    return "part-00001.parquet"


DAMAGE = ["flipped", "foreign", "truncated", "text_named_parquet", "missing_shard", "no_ledger",
          "card_of_another_ledger"]


@pytest.mark.parametrize("kind", DAMAGE)
def test_train_and_eval_refuse_a_database_that_differs_from_its_card(fixture_dbs, tmp_path, capsys, kind):
    db = shutil.copytree(fixture_dbs["ours"], tmp_path / "db")
    name = _damage(kind, db, fixture_dbs["other"])
    ckpt_before = snapshot(fixture_dbs["ckpt"])
    (tmp_path / "eval.json").write_text("{\"previous\": true}")
    code = main(["surrogate", "eval", "--ckpt", str(fixture_dbs["ckpt"]), "--db", str(db),
                 "--json", str(tmp_path / "eval.json")])
    assert name in one_line_error(code, capsys.readouterr().err)
    assert (tmp_path / "eval.json").read_text() == "{\"previous\": true}"
    assert snapshot(fixture_dbs["ckpt"]) == ckpt_before
    code = main(["surrogate", "train", "--db", str(db), "--model", "human-forward",
                 "--out", str(tmp_path / "new_ckpt"), "--epochs", "1", "--quiet"])
    assert name in one_line_error(code, capsys.readouterr().err)
    assert not (tmp_path / "new_ckpt").exists()
