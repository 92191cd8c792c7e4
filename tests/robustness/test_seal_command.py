"""``trunklab sweep seal DIR``: a database made by other means is verified, then sealed, so
``surrogate train/eval`` accept it; anything it cannot vouch for is one line, exit 2, and
the folder byte for byte as it was."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from cli_checks import one_line_error, snapshot

from trunklab.datagen.cli import main
from trunklab.datagen.io import verify_database

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "surrogates"))
from tiny_databases import write_human_db  # noqa: E402


@pytest.fixture
def hand_made(tmp_path) -> Path:
    """A database as pandas or pyarrow would write it: shards and a card, no ledger."""
    db = write_human_db(tmp_path / "db", n_subjects=12)
    (db / "ledger.jsonl").unlink()
    (db / "stats.json").unlink()  # the fixture's card records a placeholder hash
    return db


def test_the_refusal_of_an_unsealed_database_names_the_command(hand_made, tmp_path, capsys):
    line = one_line_error(main(["surrogate", "train", "--db", str(hand_made), "--model", "human-forward",
                                "--out", str(tmp_path / "ckpt"), "--quiet"]), capsys.readouterr().err)
    assert f"trunklab sweep seal {hand_made}" in line, line
    assert not (tmp_path / "ckpt").exists()


def test_seal_writes_a_card_and_ledger_that_verify_then_leaves_them_alone(hand_made, capsys):
    assert main(["sweep", "seal", str(hand_made)]) == 0
    out = capsys.readouterr().out
    assert "sealed: wrote ledger.jsonl" in out and "36 rows" in out
    entries = verify_database(hand_made)  # what train and eval run first
    assert len(entries) == 3
    card = json.loads((hand_made / "stats.json").read_text())
    from trunklab.datagen.io import content_sha256

    assert card["content_sha256"] == content_sha256(hand_made) and card["n_rows"] == 36
    before = snapshot(hand_made)
    assert main(["sweep", "seal", str(hand_made)]) == 0
    assert "already sealed" in capsys.readouterr().out and snapshot(hand_made) == before


def _flip_a_data_byte(db: Path) -> None:
    shard = db / "data" / "part-00001.parquet"
    raw = bytearray(shard.read_bytes())
    raw[len(raw) // 3] ^= 0xFF
    shard.write_bytes(bytes(raw))


def _rewrite_with_checksums(db: Path) -> None:
    for shard in sorted((db / "data").glob("*.parquet")):
        table = pq.read_table(shard)
        pq.write_table(table, shard, write_page_checksum=True, compression="none")


def _card_with_other_rows(db: Path) -> None:
    (db / "stats.json").write_text(json.dumps({"n_rows": 35}))


def _card_with_other_content(db: Path) -> None:
    (db / "stats.json").write_text(json.dumps({"content_sha256": "0" * 64, "n_rows": 36}))


def _text_named_as_shard(db: Path) -> None:
    (db / "data" / "part-00009.parquet").write_text("not parquet")


def _truncated_shard(db: Path) -> None:
    shard = db / "data" / "part-00002.parquet"
    shard.write_bytes(shard.read_bytes()[:-100])


def _stray_parquet(db: Path) -> None:
    (db / "extra.parquet").write_bytes((db / "data" / "part-00000.parquet").read_bytes())


def _other_columns(db: Path) -> None:
    shard = db / "data" / "part-00001.parquet"
    table = pq.read_table(shard)
    pq.write_table(table.drop_columns(["reason"]), shard)


def _sealed_then_changed(db: Path) -> None:
    assert main(["sweep", "seal", str(db)]) == 0
    (db / "stats.json").write_text(json.dumps({k: v for k, v in json.loads(
        (db / "stats.json").read_text()).items() if k != "content_sha256"}))
    _rewrite_with_checksums(db)  # whole shards, other bytes than the ledger records


def _unfinished_sweep(db: Path) -> None:
    (db / "sweep.json").write_text(json.dumps({"definition_sha256": "x"}))


BAD = {
    "flipped_byte_with_checksums": ((_rewrite_with_checksums, _flip_a_data_byte), "part-00001"),
    "card_counts_other_rows": ((_card_with_other_rows,), "35 rows"),
    "card_records_other_content": ((_card_with_other_content,), "changed after the card"),
    "text_file_named_part": ((_text_named_as_shard,), "part-00009"),
    "truncated_shard": ((_truncated_shard,), "part-00002"),
    "parquet_outside_data": ((_stray_parquet,), "extra.parquet"),
    "shards_with_other_columns": ((_other_columns,), "other columns"),
    "ledger_no_longer_matches": ((_sealed_then_changed,), "would certify"),
    "unfinished_sweep_run": ((_unfinished_sweep,), "--resume"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_what_seal_cannot_vouch_for_is_one_line_and_nothing_written(hand_made, capsys, case):
    edits, words = BAD[case]
    for edit in edits:
        edit(hand_made)
    capsys.readouterr()
    before = snapshot(hand_made)
    line = one_line_error(main(["sweep", "seal", str(hand_made)]), capsys.readouterr().err)
    assert words in line, line
    assert snapshot(hand_made) == before


def test_a_read_only_database_is_refused_before_writing(hand_made, capsys):
    hand_made.chmod(0o555)
    try:
        line = one_line_error(main(["sweep", "seal", str(hand_made)]), capsys.readouterr().err)
    finally:
        hand_made.chmod(0o755)
    assert "read-only" in line and not (hand_made / "ledger.jsonl").exists()


def test_a_missing_folder_is_one_line(tmp_path, capsys):
    one_line_error(main(["sweep", "seal", str(tmp_path / "nope")]), capsys.readouterr().err)
