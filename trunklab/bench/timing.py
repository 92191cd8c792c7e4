"""Median timing for the benchmarks: wall-clock and process CPU time, side by side.

Contract: :func:`median_wall_and_cpu` runs ``fn`` ``repeats`` times and returns the median
wall time and the median process CPU time, both in seconds. On a shared machine the CPU time
is the better estimate of the uncontended wall time of single-threaded work, so the benches
report both.
"""

from __future__ import annotations

import time

import numpy as np


def median_wall_and_cpu(fn, repeats: int) -> tuple[float, float]:
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return float(np.median(wall)), float(np.median(cpu))
