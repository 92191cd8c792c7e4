"""Placing samples with time stamps on a uniform grid, for readers of MAT and CSV files.

Contract: :func:`uniform_from_times(times_s, source)` returns ``(start_s, rate_hz, index,
n_grid)`` where ``index`` puts each sample on the grid ``start_s + k / rate_hz``; samples the
time stamps skip (dropped frames) are the grid points no sample lands on, so a reader can
leave them NaN and count them. Time that does not increase, or stamps that do not sit on a
uniform grid (within a quarter of a step), is an InputError: such a file needs resampling by
its owner, not guessing here.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.errors import InputError


def uniform_from_times(times_s: np.ndarray, source: str):
    t = np.asarray(times_s, dtype=float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)):
        raise InputError(f"{source}: the time stamps are missing or not finite")
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise InputError(f"{source}: time does not increase")
    dt = float(np.median(steps))
    index = np.rint((t - t[0]) / dt).astype(int)
    if np.max(np.abs(t - t[0] - index * dt)) > 0.25 * dt or np.any(np.diff(index) <= 0):
        raise InputError(f"{source}: time stamps are not on a uniform grid")
    return float(t[0]), 1.0 / dt, index, int(index[-1]) + 1


def rate_from_map(rate_hz, source: str) -> float:
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        raise InputError(f"{source}: rate_hz {rate_hz!r} is not a number") from None
    if not np.isfinite(rate) or rate <= 0:
        raise InputError(f"{source}: rate_hz {rate_hz!r} is not a sampling rate")
    return rate
