"""Provenance of a database: content hashes, package version and git commit.

``definition_sha256`` hashes the definition file's bytes, so two runs of the same file are
recognisably the same sweep. ``git_commit`` is the commit of the source tree the package was
imported from, or ``None`` outside a git checkout (an installed wheel).
"""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def package_version() -> str:
    import datagen

    return datagen.__version__


def git_commit() -> str | None:
    source_dir = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(
            ["git", "-C", str(source_dir), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and len(commit) == 40 else None
