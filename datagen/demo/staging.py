"""Where the demo writes: a stage inside ``--out``, moved into place only when every step ran.

Contract:

- :func:`check_out` refuses (``InputError``, one line) an ``--out`` that is a file, cannot be
  written, or holds demo-named outputs that no earlier demo wrote (no marker); it writes
  nothing.
- :func:`demo_outputs` names what an earlier demo left in ``--out`` (its folders, report,
  recording, figures and marker): the outputs a successful run replaces, and removes where
  it did not write them again, so the folder never mixes two runs.
- The run writes into a stage (:func:`trunklab.datagen.atomic_output.staged_dir`); a run in
  which every step ran is committed, entry by entry, with ``os.replace``. A run that fails,
  is interrupted or is killed leaves ``--out`` exactly as it was. The failed run's own files,
  report included, go to the sibling ``<out>.failed`` (an earlier one of those replaced), so
  the user can read why; where that cannot be written they are dropped, and the run says so.
- :func:`repoint` rewrites the stage's path, where steps recorded it in their JSON and
  markdown files, to the path the files end up at, so recorded paths stay valid.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from trunklab.datagen.atomic_output import check_output_dir
from trunklab.datagen.errors import InputError

MARKER = ".trunklab-demo"
OWN_FOLDERS = ("db", "surrogates", "diagnosis", "definitions", "validation")
OWN_FILES = ("report.md", "demo.json", "demo.rrd")
FIGURES = ("sweep_*.png", "loss_*.png", "eval_*.png", "diagnosis_*.png")
FAILED_SUFFIX = ".failed"
_TEXT_SUFFIXES = (".json", ".md", ".jsonl")


def check_out(out_dir: Path) -> Path:
    out_dir = check_output_dir(Path(out_dir))
    if out_dir.is_dir() and not (out_dir / MARKER).exists() and any(
            (out_dir / name).exists() for name in OWN_FOLDERS + OWN_FILES):
        raise InputError(f"--out {out_dir}: holds files the demo would overwrite; choose another --out")
    return out_dir


def demo_outputs(out_dir: Path) -> tuple[str, ...]:
    names = set(OWN_FOLDERS) | set(OWN_FILES) | {MARKER}
    if out_dir.is_dir() and (out_dir / MARKER).exists():
        for pattern in FIGURES:
            names |= {p.name for p in out_dir.glob(pattern)}
    return tuple(sorted(names))


def failed_dir(out_dir: Path) -> Path:
    out = Path(os.path.abspath(out_dir))
    return out.with_name(out.name + FAILED_SUFFIX)


def repoint(root: Path, old: Path, new: Path) -> None:
    """Replace ``old`` by ``new`` (as given, and absolute) in the text files under ``root``."""
    pairs = [(os.path.abspath(old), os.path.abspath(new)), (str(old), str(new))]
    for path in root.rglob("*"):
        if path.suffix not in _TEXT_SUFFIXES or not path.is_file() or path.is_symlink():
            continue
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
        changed = text
        for before, after in pairs:
            changed = changed.replace(before, after)
        if changed != text:
            path.write_text(changed, encoding="utf-8", errors="surrogateescape")


def keep_failed_run(stage: Path, out_dir: Path) -> Path | None:
    """Move a failed run's stage to ``<out>.failed``; ``None`` when that cannot be written."""
    target = failed_dir(out_dir)
    try:
        if target.exists() or target.is_symlink():
            if not (target / MARKER).is_file():  # not ours: never removed
                return None
            shutil.rmtree(target)
        repoint(stage, stage, target)
        os.replace(stage, target)
    except OSError:
        return None
    return target
