"""Outputs that appear whole or not at all, and output paths checked before any work.

Contract:

- :func:`check_output_file` / :func:`check_output_dir` raise an
  :class:`~trunklab.datagen.errors.InputError` (one line) when an output path cannot be
  written: a folder where a file is wanted, a file where a folder is wanted (or on the way to
  it), a read-only file or folder, a folder this process may not write in. Commands call
  them before their first expensive step, so a typo costs nothing.
- Either context manager turns a full disk or a permission error while writing into one
  line (an :class:`~trunklab.datagen.errors.InputError`).
- :func:`atomic_file` yields a temporary sibling of the target; only when the ``with`` body
  finishes is it renamed over the target (``os.replace``, atomic on one file system). A body
  that raises (or a process that is killed) leaves the previous file byte for byte.
- :func:`staged_dir` yields a hidden staging folder inside the output folder; only on success
  is each entry renamed into place, and the outputs of an earlier run that this run did not
  write (``owned`` names) are removed, so the folder never mixes two runs. Files in the folder
  that the command does not own are left alone, which is why the stage is not a sibling
  folder swapped in whole: ``--out .`` must not rename the working directory. A stage that a
  killed run left (its process id, in the stage's name, is gone) is removed by the next run.

Read-only means "no write permission bit": a user who ``chmod -w`` an output asks for it to
be kept, and that holds even for a process running as root, which ``os.access`` would allow.
"""

from __future__ import annotations

import errno
import os
import shutil
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from trunklab.datagen.errors import InputError

_STAGE_PREFIX = ".trunklab-partial-"
_UNWRITABLE = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM}
_WRITE_BITS = stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH


def nearest_existing(path: Path) -> Path:
    probe = path
    while not probe.exists() and probe != probe.parent:
        if probe.is_symlink():  # a dangling link: its target's folder must be checked
            break
        probe = probe.parent
    return probe


def check_writable_folder(folder: Path, flag: str, target: Path) -> None:
    if not folder.is_dir():
        raise InputError(f"{flag} {target}: {folder} is a file, not a folder")
    mode = folder.stat().st_mode
    if not mode & _WRITE_BITS or not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{flag} {target}: folder {folder} is read-only")


def check_output_file(path: str | Path, flag: str = "--out", overwrite: bool = True) -> Path:
    """``path`` as a Path, after checking a file can be written there (see the module doc)."""
    path = Path(path)
    if str(path) in ("", "."):
        raise InputError(f"{flag}: expected a file name")
    if path.is_dir():
        raise InputError(f"{flag} {path}: is a folder; expected a file name")
    if path.exists():
        if not overwrite:
            raise InputError(f"{flag} {path}: exists; pass --force to overwrite it")
        if not path.stat().st_mode & _WRITE_BITS:
            raise InputError(f"{flag} {path}: the existing file is read-only")
    check_writable_folder(nearest_existing(path.parent if str(path.parent) else Path(".")), flag, path)
    return path


def check_output_dir(path: str | Path, flag: str = "--out") -> Path:
    """``path`` as a Path, after checking it is (or can become) a folder we may write in."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{flag} {path}: is a file; expected a folder")
    check_writable_folder(nearest_existing(path), flag, path)
    return path


@contextmanager
def atomic_file(path: str | Path):
    """Yield a temporary path beside ``path``; rename it over ``path`` only on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        _match_new_file_mode(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        _raise_if_unwritable(exc, path)
        raise


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_file`."""
    with atomic_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


@contextmanager
def staged_dir(out_dir: str | Path, owned: tuple[str, ...] = ()):
    """Yield a staging folder; on success move its entries into ``out_dir`` (see module doc).

    ``owned``: names this command writes; an earlier run's copy that this run did not write
    again is removed at the commit. On failure the stage is removed, and ``out_dir`` too
    where this call created it.
    """
    out = Path(out_dir)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    _remove_dead_stages(out)
    stage = Path(tempfile.mkdtemp(prefix=f"{_STAGE_PREFIX}{os.getpid()}-", dir=out))
    os.chmod(stage, 0o777 & ~_umask())
    try:
        yield stage
    except BaseException as exc:
        shutil.rmtree(stage, ignore_errors=True)
        if created:
            shutil.rmtree(out, ignore_errors=True)
        _raise_if_unwritable(exc, out)
        raise
    _commit(stage, out, owned)


def _raise_if_unwritable(exc: BaseException, target: Path) -> None:
    """A full disk or a folder made read-only mid-run is the user's to fix: one line, and the
    earlier output is intact because nothing was renamed over it."""
    if isinstance(exc, OSError) and exc.errno in _UNWRITABLE:
        raise InputError(f"cannot write {target}: {exc.strerror or exc}; the earlier output "
                         "there is unchanged") from None


def _remove_dead_stages(out: Path) -> None:
    """Stages left by a killed run (their process is gone): never an output, so removed."""
    for stage in out.glob(_STAGE_PREFIX + "*"):
        pid = stage.name[len(_STAGE_PREFIX):].split("-")[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(stage, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _commit(stage: Path, out: Path, owned: tuple[str, ...]) -> None:
    trash = Path(tempfile.mkdtemp(prefix=f"{_STAGE_PREFIX}{os.getpid()}-old-", dir=out))
    written = sorted(p.name for p in stage.iterdir())
    for name in set(owned) - set(written):
        if (out / name).exists() or (out / name).is_symlink():
            os.replace(out / name, trash / name)
    # report.md last: it is the file a reader opens first, and it names the others.
    for name in sorted(written, key=lambda n: n == "report.md"):
        target = out / name
        if target.is_dir() and not target.is_symlink():
            os.replace(target, trash / name)
        os.replace(stage / name, target)
    shutil.rmtree(trash, ignore_errors=True)
    stage.rmdir()


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once, at import: os.umask can only be read by setting it, which must not race with
# another thread creating files.
_UMASK = _read_umask()


def _umask() -> int:
    return _UMASK


def _match_new_file_mode(path: Path) -> None:
    # mkstemp makes 0600 files; an output should get the mode any new file would.
    os.chmod(path, 0o666 & ~_umask())
