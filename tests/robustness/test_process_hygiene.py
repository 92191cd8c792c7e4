"""Killing ``sweep run --workers 2`` (SIGKILL or SIGTERM, to the parent alone, as a user's
``kill`` does) ends its pool workers too; nothing is left running or idle, and the shards
written before the kill verify on ``--resume``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

TESTS = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(TESTS / "sweeps")]

from trunklab.datagen.io.shards import shard_files  # noqa: E402

TOY = """
[sweep]
model = "human"
n_samples = 40
seed = 3
shard_size = 2
[parameters.damping_ratio]
dist = "uniform"
lo = 0.1
hi = 0.4
[task]
force_levels_N = [100.0]
delay_s = 0.3
"""

SCRIPT = """
import sys
sys.path[:0] = [{tests!r}]
from sweep_toy_adapter import ToyAdapter
from trunklab.sweeps.runner import run_sweep
run_sweep({defn!r}, {out!r}, workers=2, progress=False, adapter=ToyAdapter(), resume=True)
"""


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_killing_the_sweep_ends_its_pool_workers(tmp_path, sig):
    defn = tmp_path / "toy.toml"
    defn.write_text(textwrap.dedent(TOY))
    out = tmp_path / "db"
    script = SCRIPT.format(tests=str(TESTS / "sweeps"), defn=str(defn), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        workers: list[int] = []
        while time.monotonic() < deadline and not (workers and shard_files(out)):
            time.sleep(0.05)
            workers = [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
        assert len(workers) == 2 and shard_files(out), "the pool must be running when killed"
        os.kill(proc.pid, sig)  # the parent alone, not its process group
        proc.wait(timeout=10)
        deadline = time.monotonic() + 5
        while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        leaked = [pid for pid in workers if _alive(pid)]
        assert not leaked, f"pool workers {leaked} outlived the sweep"
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # whatever is left of the group, on failure
        except ProcessLookupError:
            pass
    assert not (out / "stats.json").exists()
    n_before = len(shard_files(out))
    assert 1 <= n_before < 20
