"""Output paths checked before any work: one line instead of a traceback after it.

``check_output_dir(path, flag)`` and ``check_output_file(path, flag)`` refuse, with an
:class:`InputError` naming the flag, an output whose place is taken by the wrong kind of
thing (a file where a folder is wanted, or the reverse), whose nearest existing folder is a
file, or that this process may not write (permissions, a read-only filesystem: ``os.access``
asks the kernel, so it answers for the user actually running). ``write_error`` turns an
``OSError`` raised while writing (a full disk above all) into the same kind of line.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from trunklab.datagen.errors import InputError


def _nearest_existing(path: Path) -> Path:
    probe = path.absolute()
    while not os.path.lexists(probe) and probe != probe.parent:
        probe = probe.parent
    return probe


def _writable_folder(path: Path, flag: str, shown: Path) -> None:
    if not path.is_dir():
        raise InputError(f"{flag} {shown}: {path} is a file, not a folder")
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"{flag} {shown}: {path} is not writable (read-only or no permission)")


def check_output_dir(path: str | Path, flag: str = "--out", staged_beside: bool = False) -> None:
    """``path`` is, or can be created as, a folder this process may write into;
    ``staged_beside``: its parent must take a temporary sibling too (a folder written whole
    and renamed into place)."""
    path = Path(path)
    if os.path.lexists(path) and not path.is_dir():
        raise InputError(f"{flag} {path}: exists and is not a folder")
    _writable_folder(_nearest_existing(path), flag, path)
    if staged_beside:
        _writable_folder(_nearest_existing(path.absolute().parent), flag, path)
    for inner in ("data",):  # a sweep's shard folder, where one exists already
        if (path / inner).exists():
            _writable_folder(path / inner, flag, path)


def check_output_file(path: str | Path, flag: str = "--json") -> None:
    """``path`` is, or can be created as, a file this process may write."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{flag} {path}: is a folder, not a file")
    if os.path.lexists(path) and not os.access(path, os.W_OK):
        raise InputError(f"{flag} {path}: exists and is not writable")
    _writable_folder(_nearest_existing(path.parent), flag, path)


def write_error(flag: str, path, exc: OSError, after: str = "") -> InputError:
    """One line for an ``OSError`` met while writing ``path``."""
    reason = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (
        exc.strerror or str(exc) or exc.__class__.__name__)
    return InputError(f"{flag} {path}: cannot write ({reason}){'; ' + after if after else ''}")
