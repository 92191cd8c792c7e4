"""Output paths checked before any work: one line instead of a traceback after it.

``check_output_dir(path, flag)`` refuses, with an :class:`InputError` naming the flag, a
sweep's or a checkpoint's output folder that cannot be written: the checks of
:func:`trunklab.datagen.atomic_output.check_output_dir`, which every command shares, plus a
sweep's own (its shard folder, a sibling for a staged folder); a file's output is checked by
:func:`trunklab.datagen.atomic_output.check_output_file` itself.
``check_text_file(path, flag)`` refuses an input that is not UTF-8 text (before a reader
that expects JSON or TOML meets it). ``write_error`` turns an ``OSError`` raised while writing (a full disk above all) into the
same kind of line.
"""

from __future__ import annotations

import errno
from pathlib import Path

from trunklab.datagen import atomic_output
from trunklab.datagen.errors import InputError


def check_output_dir(path: str | Path, flag: str = "--out", staged_beside: bool = False) -> None:
    """``path`` is, or can be created as, a folder this process may write into;
    ``staged_beside``: its parent must take a temporary sibling too (a folder written whole
    and renamed into place)."""
    path = atomic_output.check_output_dir(path, flag)
    if staged_beside:
        atomic_output.check_writable_folder(atomic_output.nearest_existing(path.absolute().parent), flag, path)
    if (path / "data").exists():  # a sweep's shard folder, where one exists already
        atomic_output.check_writable_folder(path / "data", flag, path)


def check_text_file(path: str | Path, flag: str) -> None:
    """``path``, if it is a readable file, holds UTF-8 text (a missing one is the reader's)."""
    try:
        Path(path).read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{flag} {path}: not UTF-8 text (expected a JSON file)") from None
    except OSError:
        pass


def write_error(flag: str, path, exc: OSError, after: str = "") -> InputError:
    """One line for an ``OSError`` met while writing ``path``."""
    reason = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (
        exc.strerror or str(exc) or exc.__class__.__name__)
    return InputError(f"{flag} {path}: cannot write ({reason}){'; ' + after if after else ''}")
