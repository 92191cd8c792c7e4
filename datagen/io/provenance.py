"""Provenance of a database: content hashes, package version and git commit.

``definition_sha256`` hashes the definition file's bytes, so two runs of the same file are
recognisably the same sweep. ``git_commit`` is the commit of the source tree the installed
distribution points at: an editable install records that folder in its ``direct_url.json``
(PEP 610); a wheel installed from an index or a file records none, and the commit is ``None``.
"""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def package_version() -> str:
    import trunklab

    return trunklab.__version__


def source_tree() -> Path | None:
    """The local folder an editable install of trunklab was made from, or ``None``."""
    import json
    from importlib import metadata
    from urllib.parse import unquote, urlparse

    # Every copy of the metadata on the path: a build leaves an egg-info in the source folder,
    # which has no direct_url.json and, with that folder on the path, is found first.
    for distribution in metadata.distributions(name="trunklab"):
        try:
            direct = json.loads(distribution.read_text("direct_url.json") or "{}")
        except ValueError:
            continue
        url = urlparse(direct.get("url", ""))
        if url.scheme == "file" and direct.get("dir_info", {}).get("editable"):
            return Path(unquote(url.path))
    return None


def git_commit() -> str | None:
    source_dir = source_tree()
    if source_dir is None:
        return None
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
