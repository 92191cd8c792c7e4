"""On-disk cache of calibrated subject parameters, shared by every process of a run.

Calibrating a Table-1 subject costs tens of CPU seconds, and sweeps, the demo and the
diagnosis each start fresh processes that need the same answer. The result is a pure
function of the model's source code, the shipped Table 2 and the request, so it is stored
under a key that hashes all three: any change to the human model or the table makes a new
key, and a stale entry can never be served.

Contract: :func:`load` returns the cached :class:`TrunkParameters` or ``None``; :func:`store`
writes one atomically (temporary name, then ``os.replace``). The folder is
``$TRUNKLAB_CACHE_DIR`` when set, otherwise ``~/.cache/trunklab``. A cache that cannot be
read or written is skipped silently: it only ever saves time.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import asdict
from functools import lru_cache
from pathlib import Path

from trunklab.datagen.human.parameters import TrunkParameters

_HUMAN_PACKAGE = Path(__file__).resolve().parent


def cache_dir() -> Path:
    root = os.environ.get("TRUNKLAB_CACHE_DIR") or Path.home() / ".cache" / "trunklab"
    return Path(root) / "calibration"


@lru_cache(maxsize=1)
def _model_fingerprint() -> str:
    digest = hashlib.sha256()
    for source in sorted(_HUMAN_PACKAGE.glob("*.py")):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()


def cache_key(table_path: Path, subject: str, mode: str, force_max_N: float | None) -> str:
    digest = hashlib.sha256(_model_fingerprint().encode())
    digest.update(Path(table_path).read_bytes())
    digest.update(json.dumps([subject, mode, force_max_N]).encode())
    return digest.hexdigest()[:32]


def load(key: str) -> TrunkParameters | None:
    try:
        payload = json.loads((cache_dir() / f"{key}.json").read_text())
        return TrunkParameters(**payload).validate()
    except (OSError, ValueError, TypeError):
        return None


def store(key: str, params: TrunkParameters) -> None:
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as handle:
            json.dump(asdict(params), handle)
        os.replace(tmp, folder / f"{key}.json")
    except OSError:
        pass
