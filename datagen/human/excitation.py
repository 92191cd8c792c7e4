"""Force profiles applied at T8 (N), sampled at the acquisition rate (2 kHz by default).

Contract: each function returns ``(t_s, force_N)``, two 1-D arrays of the same length,
starting at t = 0 with zero force (the trunk is at rest before the perturbation).
"""

from __future__ import annotations

import math

import numpy as np

from trunklab.datagen.errors import InputError

DEFAULT_FS_HZ = 2000.0
# The seed paper gives no rise time for its step perturbation; 10 ms is typical of a
# pneumatic or electromagnetic actuator and is short against the ~350 ms trunk period.
DEFAULT_RISE_TIME_S = 0.010


def _time(duration_s: float, fs_hz: float) -> np.ndarray:
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration_s: {duration_s!r} must be positive")
    if not (math.isfinite(fs_hz) and fs_hz > 0):
        raise InputError(f"fs_hz: {fs_hz!r} must be positive")
    return np.arange(int(round(duration_s * fs_hz)) + 1) / fs_hz


def step_force(force_max_N: float, duration_s: float = 2.0, rise_time_s: float = DEFAULT_RISE_TIME_S,
               fs_hz: float = DEFAULT_FS_HZ, onset_s: float = 0.0):
    """A step to ``force_max_N`` with a raised-cosine rise of ``rise_time_s`` starting at ``onset_s``."""
    t = _time(duration_s, fs_hz)
    if rise_time_s < 0:
        raise InputError(f"rise_time_s: {rise_time_s!r} must be non-negative")
    tau = t - onset_s
    if rise_time_s == 0:
        shape = (tau > 0).astype(float)
    else:
        ramp = np.clip(tau / rise_time_s, 0.0, 1.0)
        shape = 0.5 * (1.0 - np.cos(np.pi * ramp))
    return t, force_max_N * shape


def half_sine_force(force_max_N: float, pulse_s: float = 0.2, duration_s: float = 2.0,
                    fs_hz: float = DEFAULT_FS_HZ, onset_s: float = 0.0):
    """A half-sine pulse of width ``pulse_s`` and peak ``force_max_N``."""
    t = _time(duration_s, fs_hz)
    if not pulse_s > 0:
        raise InputError(f"pulse_s: {pulse_s!r} must be positive")
    tau = t - onset_s
    inside = (tau >= 0) & (tau <= pulse_s)
    return t, np.where(inside, force_max_N * np.sin(np.pi * np.clip(tau, 0, pulse_s) / pulse_s), 0.0)
