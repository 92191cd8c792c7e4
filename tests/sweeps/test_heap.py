"""Under a Dask worker's allocator setting (MALLOC_TRIM_THRESHOLD_), every large array is
mapped afresh and faulted in; inside ``heap_reuse`` it comes back from the heap. Without
the setting the block changes nothing."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from trunklab.sweeps.heap import _glibc

SCRIPT = """
import resource
import numpy as np
from trunklab.sweeps.heap import heap_reuse

def faults(n=40):
    start = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(n):
        a = np.ones(2**18)  # 2 MiB, above the fixed 128 KiB mmap threshold
        del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - start

outside = faults()
with heap_reuse():
    inside = faults()
after = faults()
print(outside, inside, after)
"""


def _faults(env: dict) -> tuple[int, int, int]:
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    return tuple(int(v) for v in out.stdout.split())


@pytest.mark.skipif(_glibc() is None, reason="glibc's mallopt is needed")
def test_large_arrays_come_back_from_the_heap_under_the_dask_setting():
    outside, inside, after = _faults({**os.environ, "MALLOC_TRIM_THRESHOLD_": "65536"})
    # 40 arrays of 512 pages each: mapped afresh, about 20 000 faults; reused, one array's
    assert outside > 10_000
    assert inside < outside / 10
    assert after > 10_000  # the worker's own setting is back once the block ends


def test_without_the_setting_the_block_changes_nothing():
    _, inside, after = _faults({k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"})
    # glibc's adaptive threshold already reuses the heap after the first free
    assert inside < 2_000 and after < 2_000
