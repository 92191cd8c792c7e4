"""On-disk cache of the population reduced basis, shared by every process of a run.

Building the basis costs about 4 CPU-s (45 exact eigen-solves and an SVD); every sweep
process, local pool parent and Dask worker would otherwise pay it once. The basis is a pure
function of the human model's source code, the sex and the numerical libraries, so it is
stored under a key hashing all three (the model fingerprint is the calibration cache's): any
change to the model makes a new key. Arrays are stored as float64 ``.npz`` and load bit-for-bit, so a loaded basis gives the
same data as a built one.

Contract: :func:`load` returns the dict of arrays or ``None``; :func:`store` writes one
atomically (temporary name, then ``os.replace``), under ``$TRUNKLAB_CACHE_DIR/population_basis``
(default ``~/.cache/trunklab``). A cache that cannot be read or written is skipped silently.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from trunklab.datagen.human.calibration_cache import _model_fingerprint


def _path(sex: str) -> Path:
    root = os.environ.get("TRUNKLAB_CACHE_DIR") or Path.home() / ".cache" / "trunklab"
    import scipy

    # The library versions too: another LAPACK may round differently, and a basis loaded
    # from disk must be the bits this process would build.
    text = f"{_model_fingerprint()}:{sex}:{np.__version__}:{scipy.__version__}"
    key = hashlib.sha256(text.encode()).hexdigest()[:32]
    return Path(root) / "population_basis" / f"{key}.npz"


def load(sex: str) -> dict[str, np.ndarray] | None:
    try:
        with np.load(_path(sex), allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except (OSError, ValueError, KeyError):
        return None


def store(sex: str, arrays: dict[str, np.ndarray]) -> None:
    path = _path(sex)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp.npz")
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(tmp, path)
    except OSError:
        pass
