"""``trunklab sweep seal DIR``: verify a database made by other means and write its ledger.

Contract: :func:`check_and_seal` reads every shard of ``DIR`` whole, with its Parquet page
checksums verified where the writer stored them, and refuses (an
:class:`~trunklab.datagen.errors.InputError`, one line naming the shard or the file) when

- a Parquet file lies outside ``data/part-*.parquet`` (readers would not see it, the ledger
  would), or a shard's footer or a page does not decode, or its checksum fails;
- the shards disagree on their columns or on the definition and seed in their provenance;
- the card (``stats.json``, where present) counts other rows or shards, or records another
  ``content_sha256`` than the data hold now: the data changed after the card was written;
- a ledger is present and does not match the shards (sealing again would certify damage),
  or the folder holds a sweep of ``sweep run`` (its ``sweep.json``) that does not verify:
  an unfinished or damaged sweep is completed with ``--resume``, never sealed as it is;
- the folder cannot be written.

Only then is the ledger written (``seal_database``), with the definition hash and seed that
the shards' provenance records, and bound into ``stats.json``; a database without a card
gets a minimal one (content hash, row, shard and status counts) from the data it just read. A database already sealed and intact is left
byte for byte as it is. Nothing is written before every check has passed.

What it cannot verify: that the numbers are what a model would give (a hand-made database
is vouched for by whoever seals it), and pages of a writer that stored no checksums (pyarrow
writes none by default), which decode but carry nothing to check against.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from trunklab.datagen.atomic_output import check_writable_folder
from trunklab.datagen.errors import InputError
from trunklab.datagen.io.dataset import table_digest
from trunklab.datagen.io.ledger import LEDGER, data_files, read_ledger, seal_database, shard_mismatch
from trunklab.datagen.io.schema import decode_metadata
from trunklab.datagen.io.shards import DATA_DIR, MANIFEST, read_shard, shard_files, write_atomic_bytes


@dataclass(frozen=True)
class SealOutcome:
    n_shards: int
    n_rows: int
    content_sha256: str
    already_sealed: bool
    card: str  # "checked" (rows and content hash against stats.json), "rows", or "written"


def check_and_seal(path: str | Path, flag: str = "seal") -> SealOutcome:
    """Verify the database at ``path`` and seal it (see the module docstring)."""
    root = Path(path)
    if not root.is_dir():
        raise InputError(f"{flag} {path}: not a folder")
    shards = shard_files(root)
    if not shards:
        raise InputError(f"{flag} {path}: no shards under {DATA_DIR}/part-*.parquet")
    stray = sorted(set(data_files(root)) - set(shards))
    if stray:
        raise InputError(f"{flag} {path}: {stray[0].relative_to(root)} is not a shard under "
                         f"{DATA_DIR}/part-*.parquet; move or remove it before sealing")
    digest, n_rows, reference, provenance = hashlib.sha256(), 0, None, None
    status_counts: dict[str, int] = {}
    for file in shards:
        table = read_shard(file)  # every page decoded, checksums verified where written
        name = file.relative_to(root).as_posix()
        if reference is None:
            reference = table.schema.remove_metadata()
            try:
                provenance = _provenance(table.schema)
            except (ValueError, UnicodeDecodeError):
                raise InputError(f"{flag} {path}: {name}: trunklab.* metadata is not valid JSON") from None
        elif not table.schema.remove_metadata().equals(reference):
            raise InputError(f"{flag} {path}: {name} has other columns or types than "
                             f"{shards[0].relative_to(root).as_posix()}")
        else:
            try:
                other = _provenance(table.schema)
            except (ValueError, UnicodeDecodeError):
                other = None
            if other != provenance:
                raise InputError(f"{flag} {path}: {name} was written by another definition or seed "
                                 "than the first shard")
        digest.update(table_digest(table))
        n_rows += table.num_rows
        if "status" in table.column_names:
            for status in table.column("status").to_pylist():
                status_counts[str(status)] = status_counts.get(str(status), 0) + 1
    content = digest.hexdigest()
    if (root / MANIFEST).exists():
        from trunklab.datagen.io.ledger import verify_database

        try:
            verify_database(root, flag=flag)
        except InputError as exc:
            raise InputError(f"{exc} (a database of sweep run: complete or repair it with "
                             "sweep run --resume, never seal it)") from None
    card = _check_card(root, flag, path, len(shards), n_rows, content)
    sealed = _check_existing_ledger(root, flag, path, provenance)
    if sealed:
        return SealOutcome(len(shards), n_rows, content, True, card)
    check_writable_folder(root, flag, root)
    if card == "written":
        card_stats = {"content_sha256": content, "n_rows": n_rows, "n_shards": len(shards)}
        if status_counts:
            card_stats.update(n_ok=status_counts.get("ok", 0), n_failed=n_rows - status_counts.get("ok", 0),
                              status_counts=dict(sorted(status_counts.items())))
        write_atomic_bytes(root / "stats.json", json.dumps(card_stats, indent=2).encode())
    definition_sha256, seed = provenance
    seal_database(root, definition_sha256=definition_sha256, seed=seed)
    return SealOutcome(len(shards), n_rows, content, False, card)


def _provenance(schema) -> tuple[str, int]:
    """(definition hash, seed) the shard says made it; a hand-made one says neither."""
    prov = decode_metadata(schema).get("provenance")
    prov = prov if isinstance(prov, dict) else {}
    sha, seed = prov.get("definition_sha256"), prov.get("seed")
    return (sha if isinstance(sha, str) else "hand-made",
            seed if isinstance(seed, int) and not isinstance(seed, bool) else 0)


def _check_card(root: Path, flag: str, path, n_shards: int, n_rows: int, content: str) -> str:
    stats_path = root / "stats.json"
    if not stats_path.is_file():
        return "written"
    try:
        card = json.loads(stats_path.read_bytes())
    except (OSError, ValueError):
        raise InputError(f"{flag} {path}: stats.json is not readable JSON; remove it to seal "
                         "the data as they are") from None
    if not isinstance(card, dict):
        raise InputError(f"{flag} {path}: stats.json is not a JSON object")
    if "n_rows" in card and card["n_rows"] != n_rows:
        raise InputError(f"{flag} {path}: stats.json counts {card['n_rows']} rows, the shards "
                         f"hold {n_rows}")
    if "n_shards" in card and card["n_shards"] != n_shards:
        raise InputError(f"{flag} {path}: stats.json counts {card['n_shards']} shards, "
                         f"{DATA_DIR}/ holds {n_shards}")
    recorded = card.get("content_sha256")
    if recorded is None:
        return "rows"
    if recorded != content:
        raise InputError(f"{flag} {path}: the data's content_sha256 {content[:12]} is not the "
                         f"{str(recorded)[:12]} that stats.json records: the data changed after "
                         "the card was written (remove stats.json to seal them as they are)")
    return "checked"


def _check_existing_ledger(root: Path, flag: str, path, provenance) -> bool:
    """True when a ledger is there and matches every shard; refused when it does not."""
    entries = read_ledger(root)
    if entries is None:
        return False
    by_file = {e["file"]: e for e in entries.values()}
    for file in shard_files(root):
        name = file.relative_to(root).as_posix()
        entry = by_file.get(name)
        why = "not in the ledger" if entry is None else shard_mismatch(
            root, entry, name, entry["n_rows"], entry["definition_sha256"], entry["seed"])
        if why:
            raise InputError(f"{flag} {path}: {name}: {why}; sealing again would certify a "
                             f"changed shard (remove {LEDGER} to seal the data as they are)")
    if len(by_file) != len(shard_files(root)):
        raise InputError(f"{flag} {path}: {LEDGER} lists shards that are missing "
                         f"(remove {LEDGER} to seal the data as they are)")
    try:
        from trunklab.datagen.io.ledger import verify_database

        verify_database(root, flag=flag)
    except InputError:
        return False  # whole shards, but the card does not record this ledger: bind it
    return True
