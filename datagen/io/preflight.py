"""Output paths checked before any work: one line instead of a traceback after it.

``check_output_dir(path, flag)`` and ``check_output_file(path, flag)`` refuse, with an
:class:`InputError` naming the flag, an output whose place is taken by the wrong kind of
thing (a file where a folder is wanted, or the reverse), whose nearest existing folder is a
file, or that is read-only: the checks of :mod:`trunklab.datagen.atomic_output`, which every
command shares, plus a sweep's own (its shard folder, a sibling for a staged folder).
``write_error`` turns an ``OSError`` raised while writing (a full disk above all) into the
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


def check_output_file(path: str | Path, flag: str = "--json") -> None:
    """``path`` is, or can be created as, a file this process may write."""
    atomic_output.check_output_file(path, flag)


def write_error(flag: str, path, exc: OSError, after: str = "") -> InputError:
    """One line for an ``OSError`` met while writing ``path``."""
    reason = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (
        exc.strerror or str(exc) or exc.__class__.__name__)
    return InputError(f"{flag} {path}: cannot write ({reason}){'; ' + after if after else ''}")
