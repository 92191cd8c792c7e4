"""Engines that compute shards: in-process, a local process pool, or a Dask cluster.

Every engine yields ``(shard_index, table)`` pairs as shards finish, in any order; the
runner writes them. Workers only compute: they return Arrow tables and never touch the
output directory, so a Dask cluster needs no shared filesystem and a killed sweep never
leaves a half-written shard. The result of a shard depends only on its task, so the engine
and the worker count cannot change the data.

Pool workers die with the sweep: each asks the kernel for SIGKILL when its parent dies
(Linux ``PR_SET_PDEATHSIG``) and, where that is unavailable, watches its parent's pid from a
daemon thread. A ``kill -9`` or SIGTERM of ``sweep run`` leaves no idle worker behind.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import threading
import time
import warnings
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np
import pyarrow as pa

from trunklab.datagen.effects.plugins import load_plugins
from trunklab.datagen.errors import InputError
from trunklab.datagen.io.schema import rows_to_table
from trunklab.sweeps.heap import heap_reuse
from trunklab.sweeps.plan import ShardTask


def single_threaded_blas():
    """One BLAS thread while a shard computes. Parallelism belongs to the samples (one per
    worker): threaded BLAS inside N workers on N cores oversubscribes them, and a threaded
    reduction may sum in another order, which would make the data depend on the engine."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # without threadpoolctl, BLAS keeps its own setting
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def compute_shard(task: ShardTask) -> tuple[int, pa.Table]:
    # A pool or Dask worker imports the user's effect modules before its first shard (a
    # no-op where they are already loaded, as in a forked pool worker).
    load_plugins(task.definition.plugins)
    # A blowing-up sample floods stderr with floating-point warnings; it is recorded as an
    # `unstable` row with its reason instead, so the warnings carry nothing the data lacks.
    with heap_reuse(), single_threaded_blas(), warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        rows = task.adapter.run_shard(task.definition, task.samples, task.conditions)
    schema = task.adapter.layout(task.definition).arrow_schema()
    return task.index, rows_to_table(rows, schema)


def iter_serial(tasks: list[ShardTask]) -> Iterator[tuple[int, pa.Table]]:
    for task in tasks:
        yield compute_shard(task)


_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    """Pool-worker initializer: end this worker when the sweep process that started it ends."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        armed = libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):
        armed = False
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:
        def watch():
            while os.getppid() == parent_pid:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, daemon=True, name="trunklab-parent-watch").start()


def iter_pool(tasks: list[ShardTask], workers: int) -> Iterator[tuple[int, pa.Table]]:
    """Start the pool now (before the caller opens its progress bar, so no other thread of
    ours exists when the workers fork) and yield shards as they finish."""
    # fork: workers inherit the imported model code instead of re-importing it per process.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=_die_with_parent, initargs=(os.getpid(),))
    futures = [pool.submit(compute_shard, task) for task in tasks]

    def results():
        try:
            for future in as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()
            pool.shutdown(wait=True)

    return results()


def connect(address: str, timeout_s: float = 10.0):
    from distributed import Client

    if "://" not in address:
        raise InputError(f"--scheduler {address!r}: expected an address like tcp://HOST:PORT")
    try:
        return Client(address, timeout=timeout_s)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect ({exc})") from None


def _set_worker_profiler(running: bool, dask_worker=None) -> bool:
    """Stop or restart a Dask worker's statistical profiler; whether it was running."""
    sampler = dask_worker.periodic_callbacks.get("profile")
    if sampler is None:
        return False
    was_running = sampler.is_running()
    sampler.start() if running else sampler.stop()
    return was_running


def iter_dask(tasks: list[ShardTask], client) -> Iterator[tuple[int, pa.Table]]:
    """Shards on the cluster of ``client`` (from :func:`connect`); closes the client.

    The workers' statistical profiler is paused while the shards run and restarted after:
    it samples the computing thread's stack every 10 ms under the GIL, which made a
    24-reach rod-model shard 1.28 times slower on a one-worker cluster (1.58 s against
    1.24 s with it off, 1.29 s in-process; 3 % on a human shard).
    """
    from distributed import as_completed as dask_completed

    profiling: dict = {}
    try:
        profiling = client.run(_set_worker_profiler, False)
        keys = [f"trunklab-shard-{t.definition.sha256[:12]}-{t.index:05d}" for t in tasks]
        futures = client.map(compute_shard, tasks, key=keys, pure=False)
        for _future, result in dask_completed(futures, with_results=True):
            yield result
    finally:
        resume = [worker for worker, was_running in profiling.items() if was_running]
        if resume:
            try:
                client.run(_set_worker_profiler, True, workers=resume)
            except Exception:  # a worker that left meanwhile has no profiler to restart
                pass
        client.close()
