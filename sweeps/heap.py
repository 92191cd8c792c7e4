"""Large temporaries reused from the heap while a shard computes, under a Dask worker's
allocator settings.

Contract: ``with heap_reuse():`` is a no-op unless the process was started with
``MALLOC_TRIM_THRESHOLD_`` set (Dask's nanny starts every worker with 65536) on glibc.
There, inside the block, allocations up to 32 MiB come from the heap and freed memory is
kept for the next one; on exit the process's own settings are restored and the heap is
trimmed, so the memory goes back to the system as the worker's settings intend.

Why: that variable turns off glibc's adaptive mmap threshold, so every array over 128 KiB is
mapped afresh and its pages faulted in on first touch. A 24-reach rod-model shard allocates
a dozen such arrays (recorded positions, tensions, outputs); in a Dask worker it took 3600
page faults against 20 in-process, and 0.339 against 0.314 CPU-s (one-worker cluster,
shards alternating with in-process runs).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_REUSE_MMAP_THRESHOLD = 32 * 2**20  # glibc's largest on 64-bit
_REUSE_TRIM_THRESHOLD = 256 * 2**20
_DEFAULT_MMAP_THRESHOLD = 128 * 2**10


@functools.lru_cache(maxsize=1)
def _glibc():
    try:
        libc = ctypes.CDLL("libc.so.6")
        return libc if hasattr(libc, "mallopt") and hasattr(libc, "malloc_trim") else None
    except OSError:
        return None


@contextlib.contextmanager
def heap_reuse():
    trim = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    libc = _glibc() if trim else None
    if libc is None:
        yield
        return
    libc.mallopt(_M_MMAP_THRESHOLD, _REUSE_MMAP_THRESHOLD)
    libc.mallopt(_M_TRIM_THRESHOLD, _REUSE_TRIM_THRESHOLD)
    try:
        yield
    finally:
        libc.mallopt(_M_TRIM_THRESHOLD, int(trim))
        libc.mallopt(_M_MMAP_THRESHOLD, int(os.environ.get("MALLOC_MMAP_THRESHOLD_", _DEFAULT_MMAP_THRESHOLD)))
        libc.malloc_trim(0)
