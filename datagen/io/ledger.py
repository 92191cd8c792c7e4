"""The shard ledger: what every shard of a database is, recorded the moment it is written.

``DIR/ledger.jsonl`` beside the card holds one JSON object per shard::

    {"shard": 3, "file": "data/part-00003.parquet", "sha256": "…", "bytes": 18211,
     "n_rows": 48, "definition_sha256": "…", "seed": 7}

A line is appended (and fsynced) right after the shard's atomic rename, so a sweep killed at
any point leaves a ledger that names only whole shards; a shard renamed but killed before its
line, or a torn last line, counts as unrecorded and is recomputed on ``--resume``. A later line
for a shard supersedes an earlier one. When the card is written the ledger is rewritten
compacted (one line per shard, in index order) and ``stats.json`` records its ``ledger_sha256``,
binding card, ledger and shard bytes together.

:func:`shard_mismatch` says why a kept shard cannot be trusted (``--resume``);
:func:`verify_database` checks a whole database against its card and ledger (``surrogate
train`` and ``eval``) and raises :class:`InputError` naming the first shard that differs.
Hashing reads each shard's bytes once; nothing is decoded.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from trunklab.datagen.errors import InputError

LEDGER = "ledger.jsonl"
_FIELDS = {"shard": int, "file": str, "sha256": str, "bytes": int, "n_rows": int,
           "definition_sha256": str, "seed": int}


def file_sha256(path: Path) -> str:
    with open(path, "rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()


def shard_entry(out_dir: Path, index: int, path: Path, n_rows: int, definition_sha256: str,
                seed: int) -> dict:
    path = Path(path)
    return {"shard": index, "file": path.relative_to(out_dir).as_posix(),
            "sha256": file_sha256(path), "bytes": path.stat().st_size, "n_rows": int(n_rows),
            "definition_sha256": definition_sha256, "seed": int(seed)}


def append_entry(out_dir: Path, entry: dict) -> None:
    path = Path(out_dir) / LEDGER
    # After a torn last line (a run killed mid-append) start a fresh line, or this entry
    # would be glued to the fragment and lost with it.
    torn = False
    try:
        with open(path, "rb") as handle:
            handle.seek(-1, os.SEEK_END)
            torn = handle.read(1) != b"\n"
    except OSError:  # no ledger yet, or an empty one
        pass
    with open(path, "a", encoding="utf-8") as handle:
        handle.write(("\n" if torn else "") + json.dumps(entry, sort_keys=True) + "\n")
        handle.flush()
        os.fsync(handle.fileno())


def _valid(entry) -> bool:
    return isinstance(entry, dict) and all(
        isinstance(entry.get(k), t) and not isinstance(entry.get(k), bool) for k, t in _FIELDS.items())


def read_ledger(out_dir: Path) -> dict[int, dict] | None:
    """Entries by shard index (the last line per shard wins); ``None`` without a ledger."""
    path = Path(out_dir) / LEDGER
    try:
        text = path.read_bytes().decode("utf-8", errors="replace")
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the ledger ({exc.strerror})") from None
    entries: dict[int, dict] = {}
    for line in text.splitlines():
        try:
            entry = json.loads(line)
        except ValueError:
            continue  # a torn line of a killed run: that shard is unrecorded
        if _valid(entry):
            entries[entry["shard"]] = entry
    return entries


def ledger_bytes(entries: dict[int, dict]) -> bytes:
    return "".join(json.dumps(entries[k], sort_keys=True) + "\n" for k in sorted(entries)).encode()


def shard_mismatch(out_dir: Path, entry: dict | None, file: str, n_rows: int,
                   definition_sha256: str, seed: int) -> str | None:
    """Why the shard at ``out_dir/file`` is not the one this sweep wrote, or ``None``."""
    path = Path(out_dir) / file
    if entry is None:
        return "not in the ledger"
    if entry["file"] != file:
        return f"the ledger names {entry['file']}"
    if entry["definition_sha256"] != definition_sha256:
        return f"written by another definition ({entry['definition_sha256'][:12]})"
    if entry["seed"] != seed:
        return f"written with seed {entry['seed']}, not {seed}"
    if entry["n_rows"] != n_rows:
        return f"{entry['n_rows']} rows recorded, {n_rows} expected"
    try:
        size = path.stat().st_size
    except OSError:
        return "missing"
    if size != entry["bytes"]:
        return f"{size} bytes, the ledger recorded {entry['bytes']}"
    if file_sha256(path) != entry["sha256"]:
        return "its sha256 differs from the ledger's"
    return None


def data_files(root: Path) -> list[Path]:
    """Every Parquet file a reader of ``root`` would read (hidden temporaries excluded)."""
    return sorted(p for p in Path(root).rglob("*.parquet") if not p.name.startswith((".", "_")))


def verify_database(path: str | Path, flag: str = "--db") -> dict[int, dict]:
    """Check every shard of the database at ``path`` against its ledger and card.

    Refused, with one line naming the shard: no ledger, a shard the ledger does not list, one
    it lists that is missing, one whose size or sha256 differs, shards of two definitions or
    seeds, and a card (``stats.json``) that records another ledger or another shard count.
    """
    root = Path(path)
    entries = read_ledger(root)
    if entries is None:
        raise InputError(f"{flag} {path}: no {LEDGER}, so its shards cannot be verified "
                         "(rerun the sweep, or check and seal a database made by other means "
                         f"with: trunklab sweep seal {path})")
    by_file = {e["file"]: e for e in entries.values()}
    files = data_files(root)
    for file in files:
        name = file.relative_to(root).as_posix()
        entry = by_file.get(name)
        if entry is None:
            raise InputError(f"{flag} {path}: {name} is not in the ledger (a foreign file?)")
        why = shard_mismatch(root, entry, name, entry["n_rows"], entry["definition_sha256"],
                             entry["seed"])
        if why:
            raise InputError(f"{flag} {path}: {name}: {why}; the database is damaged")
    present = {f.relative_to(root).as_posix() for f in files}
    missing = sorted(set(by_file) - present)
    if missing:
        raise InputError(f"{flag} {path}: {missing[0]} is in the ledger but missing")
    if len({(e["definition_sha256"], e["seed"]) for e in entries.values()}) > 1:
        raise InputError(f"{flag} {path}: the ledger mixes shards of different definitions or seeds")
    _check_card(root, entries, flag, path)
    return entries


def _check_card(root: Path, entries: dict, flag: str, path) -> None:
    stats_path = root / "stats.json"
    try:
        stats = json.loads(stats_path.read_bytes())
    except FileNotFoundError:
        raise InputError(f"{flag} {path}: no stats.json (the card is written when a sweep "
                         "completes; finish it with --resume)") from None
    except (OSError, ValueError):
        raise InputError(f"{flag} {path}: stats.json is not readable JSON") from None
    if not isinstance(stats, dict):
        raise InputError(f"{flag} {path}: stats.json is not a JSON object")
    expected = hashlib.sha256(ledger_bytes(entries)).hexdigest()
    if stats.get("ledger_sha256") != expected:
        raise InputError(f"{flag} {path}: stats.json does not record this ledger "
                         "(card and shards disagree)")
    if stats.get("n_shards") != len(entries) or stats.get("n_rows") != sum(
            e["n_rows"] for e in entries.values()):
        raise InputError(f"{flag} {path}: stats.json counts other shards or rows than the ledger")


def seal_database(path: str | Path, definition_sha256: str = "hand-made", seed: int = 0) -> dict:
    """Record a ledger for a database written by other means than ``sweep run`` (shards in
    file order) and bind it into ``stats.json``, keeping that file's other keys. Whoever seals
    vouches for the bytes as they are now; later changes are then detected."""
    import pyarrow.parquet as pq

    from trunklab.datagen.io.shards import write_atomic_bytes

    root = Path(path)
    entries = {}
    for index, file in enumerate(data_files(root)):
        n_rows = pq.ParquetFile(file).metadata.num_rows
        entries[index] = shard_entry(root, index, file, n_rows, definition_sha256, seed)
    write_atomic_bytes(root / LEDGER, ledger_bytes(entries))
    stats_path = root / "stats.json"
    stats = json.loads(stats_path.read_bytes()) if stats_path.is_file() else {}
    stats.update(ledger_sha256=hashlib.sha256(ledger_bytes(entries)).hexdigest(),
                 n_shards=len(entries), n_rows=sum(e["n_rows"] for e in entries.values()))
    write_atomic_bytes(stats_path, json.dumps(stats, indent=2).encode())
    return stats
