"""Signal steps between a lab's channels and the model's time base.

Contract:

- :func:`resample(values, rate_hz, start_s, grid_s)`: ``values`` sampled at ``rate_hz`` from
  ``start_s`` onto the times ``grid_s`` (uniform, at the model's rate). Where the grid is the
  channel's own samples, they are taken as they are (no filter, no interpolation). Going to a
  lower rate, a zero-phase 8th-order Butterworth low-pass at 80% of the new Nyquist frequency
  (scipy ``sosfiltfilt``) removes what would alias, then a cubic spline samples the grid.
  Going to a higher rate, the cubic spline alone (nothing can alias; it is reported).
- :func:`step_onset(t, force)`: the time the force first rises 5% of its step above its
  starting baseline (median of the first 10% of the record), linearly interpolated between
  samples, where it then stays above for 5 samples; the step is the 95th percentile minus the
  baseline, robust to one spike. Callers pass the force as the model will see it (after
  :func:`anti_alias`), so a tone the time base cannot hold does not move the onset.
- :func:`fill_gaps(values, rate_hz, max_gap_s)`: NaN runs no longer than ``max_gap_s``
  between valid samples are filled by shape-preserving cubic (PCHIP) interpolation; longer
  runs and runs at either end stay NaN. Returns the filled array and the gaps found.
- :func:`clipped_fraction(values)`: the fraction of samples sitting exactly on the record's
  extreme value in runs of 5 or more, the signature of an amplifier or ADC at its limit; only
  the extreme farther from the record's starting level counts (a sensor at rest may sit on
  the other), and a record without noise at rest cannot tell a plateau from clipping (0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.signal import butter, sosfiltfilt

ANTI_ALIAS_FRACTION = 0.8
ONSET_FRACTION = 0.05
ONSET_HOLD_SAMPLES = 5


@dataclass(frozen=True)
class Gap:
    start_s: float
    duration_s: float
    filled: bool


def resample(values: np.ndarray, rate_hz: float, start_s: float, grid_s: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    position = (np.asarray(grid_s) - start_s) * rate_hz
    index = np.rint(position).astype(int)
    if (np.allclose(position, index, atol=1e-6) and index[0] >= 0 and index[-1] < values.size
            and np.all(np.diff(index) == 1)):
        return values[index].copy()
    target_rate = 1.0 / float(np.median(np.diff(grid_s)))
    times = start_s + np.arange(values.size) / rate_hz
    return CubicSpline(times, anti_alias(values, rate_hz, target_rate))(grid_s)


def anti_alias(values: np.ndarray, rate_hz: float, target_rate_hz: float) -> np.ndarray:
    """``values`` without what would alias at ``target_rate_hz`` (unchanged when not lower)."""
    if target_rate_hz >= rate_hz * (1 - 1e-9):
        return np.asarray(values, dtype=float)
    cutoff = ANTI_ALIAS_FRACTION * 0.5 * target_rate_hz
    return sosfiltfilt(butter(8, cutoff, fs=rate_hz, output="sos"), values)


def step_onset(t: np.ndarray, force: np.ndarray) -> tuple[float, float, float]:
    """(onset time, baseline, step size) of a push; the step size is signed."""
    n0 = max(3, force.size // 10)
    baseline = float(np.median(force[:n0]))
    high, low = np.percentile(force, [95, 5])
    step = (high - baseline) if abs(high - baseline) >= abs(low - baseline) else (low - baseline)
    if step == 0:
        return float("nan"), baseline, 0.0
    rel = (force - baseline) / step
    # The push is where the force rises and stays up: a lone spike over 5% is not it.
    above = rel >= ONSET_FRACTION
    window = min(ONSET_HOLD_SAMPLES, force.size)
    held = np.convolve(above, np.ones(window), mode="full")[window - 1:] >= window
    ks = np.flatnonzero(held)
    if ks.size == 0 or ks[0] == 0:
        return float(t[0]), baseline, float(step)
    k = int(ks[0])
    frac = (ONSET_FRACTION - rel[k - 1]) / (rel[k] - rel[k - 1])
    return float(t[k - 1] + frac * (t[k] - t[k - 1])), baseline, float(step)


def fill_gaps(values: np.ndarray, rate_hz: float, max_gap_s: float) -> tuple[np.ndarray, list[Gap]]:
    values = np.array(values, dtype=float)
    missing = ~np.isfinite(values) if values.ndim == 1 else ~np.all(np.isfinite(values), axis=-1)
    if not missing.any():
        return values, []
    edges = np.diff(np.concatenate([[0], missing.astype(int), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    valid = np.flatnonzero(~missing)
    gaps = []
    fill = None
    if valid.size >= 2:
        fill = PchipInterpolator(valid, values[valid], axis=0, extrapolate=False)
    for a, b in zip(starts, stops):
        inner = a > 0 and b < values.shape[0]
        short = (b - a) / rate_hz <= max_gap_s + 1e-12
        filled = bool(inner and short and fill is not None)
        if filled:
            values[a:b] = fill(np.arange(a, b))
        gaps.append(Gap(a / rate_hz, (b - a) / rate_hz, filled))
    return values, gaps


def clipped_fraction(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size < 10 or np.ptp(values) == 0:
        return 0.0
    # Only the extreme away from where the record starts: at rest a quiet, finely quantised
    # sensor may sit on its own extreme, which is not clipping.
    rest = values[: max(3, values.size // 10)]
    if np.ptp(rest) == 0:
        return 0.0  # a noiseless record: a flat plateau and a clipped one look alike
    baseline = float(np.median(rest))
    extreme = values.max() if values.max() - baseline >= baseline - values.min() else values.min()
    at = np.concatenate([[0], (values == extreme).astype(int), [0]])
    edges = np.diff(at)
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    return int(runs[runs >= 5].sum()) / values.size
