"""Tiny databases and trained checkpoints shared by the surrogate tests (built once)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from tiny_databases import write_elephant_db, write_human_db  # noqa: E402


@pytest.fixture(scope="session")
def human_db(tmp_path_factory) -> Path:
    return write_human_db(tmp_path_factory.mktemp("db") / "human", n_subjects=80)


@pytest.fixture(scope="session")
def elephant_db(tmp_path_factory) -> Path:
    return write_elephant_db(tmp_path_factory.mktemp("db") / "elephant", n_trunks=300)


@pytest.fixture(scope="session")
def human_forward_ckpt(human_db, tmp_path_factory) -> Path:
    from trunklab.surrogates import train_surrogate

    out = tmp_path_factory.mktemp("ckpt") / "human-forward"
    train_surrogate(human_db, "human-forward", out, epochs=150, seed=0, progress=False)
    return out
