"""Second-order response identification from a T8 step response, as the experiment does it.

Contract: :func:`identify_response` takes time (s), T8 displacement (m) and force (N) of one
trial, measured or simulated alike, and returns :class:`ResponseFeatures`:

- d0 = the overshoot (maximum displacement) and K = F_max/d0;
- ω_d from the spacing of the successive extrema of the oscillation about the final level
  (peaks and troughs, half a damped period apart);
- ε from the logarithmic decrement of those extrema, ζ = δ/√(π² + δ²) per half cycle;
- ω_n = ω_d/√(1−ε²) and M = K/ω_n² (ω_n in rad/s).

Extrema are located to sub-sample accuracy with a least-squares parabola through the samples
around each; lobes are split with hysteresis so noise near the final level makes no false
extrema; the final level comes from the extrema themselves (Aitken's Δ²), not from a tail
that may still ring; the decay is fitted over every extremum clear of the noise floor.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from trunklab.datagen.errors import InputError

# An extremum counts if its amplitude about the final level is this many times the noise
# level estimated from the tail, and at least this fraction of the first swing.
_NOISE_FACTOR = 6.0
_MIN_FRACTION = 0.01
_TAIL_FRACTION = 0.2
_MAX_EXTREMA = 8


@dataclass(frozen=True)
class ResponseFeatures:
    d0_m: float
    K_N_per_m: float
    M_kg: float
    wn_Hz: float
    wd_Hz: float
    damping_ratio: float

    def as_dict(self) -> dict:
        return asdict(self)


def _polyfit_parabola(tau: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.polyfit(tau, y, 2)


@lru_cache(maxsize=64)
def _parabola_solver(dt_s: float, first_offset: int, width: int) -> np.ndarray:
    """Pseudo-inverse (3, width) of the Vandermonde matrix of a uniform window."""
    grid = (first_offset + np.arange(width)) * dt_s
    return np.linalg.pinv(np.vander(grid, 3))


class _UniformParabola:
    """Least-squares parabolas on a uniform grid, one cached pseudo-inverse per window shape.

    Equal to ``np.polyfit(tau, y, 2)`` to round-off, at a small fraction of its overhead,
    for samples at t_k = t_0 + k·dt (the window's offsets are then whole steps).
    """

    def __init__(self, dt_s: float):
        self.dt_s = dt_s

    def __call__(self, tau: np.ndarray, y: np.ndarray) -> np.ndarray:
        return _parabola_solver(self.dt_s, int(round(tau[0] / self.dt_s)), len(tau)) @ y


def _local_extremum(t: np.ndarray, y: np.ndarray, i: int, half_width: int,
                    fit=_polyfit_parabola) -> tuple[float, float]:
    """Vertex of a least-squares parabola through the samples around index ``i``.

    With ``half_width`` 1 this is the classic three-point interpolation; wider windows average
    measurement noise away.
    """
    lo, hi = max(i - half_width, 0), min(i + half_width + 1, len(y))
    if hi - lo < 3:
        return float(t[i]), float(y[i])
    tau = t[lo:hi] - t[i]
    c2, c1, c0 = fit(tau, y[lo:hi])
    if c2 == 0 or abs(-c1 / (2 * c2)) > tau[-1] - tau[0]:
        return float(t[i]), float(y[i])
    vertex = -c1 / (2.0 * c2)
    return float(t[i] + vertex), float(c0 - c1 * c1 / (4.0 * c2))


def _extrema(t, oscillation, start, threshold, half_width, fit=_polyfit_parabola) -> list[tuple[float, float]]:
    """Alternating extrema (time, value) of ``oscillation`` from the first peak at ``start``.

    Lobes are separated by sign changes with hysteresis: the sign only flips once the signal
    passes ``threshold`` on the other side, so noise around zero makes no false lobes.
    """
    x = oscillation[start:]
    sign = np.where(x > threshold, 1, np.where(x < -threshold, -1, 0))
    if not sign.any():
        return [_local_extremum(t, oscillation, start, half_width, fit)]
    # Carry the last definite sign through the noise band.
    index = np.where(sign != 0, np.arange(len(sign)), 0)
    np.maximum.accumulate(index, out=index)
    held = sign[index]
    held[: np.flatnonzero(sign)[0]] = sign[np.flatnonzero(sign)[0]]
    boundaries = np.flatnonzero(np.diff(held) != 0) + 1
    lobes = np.split(np.arange(len(x)), boundaries)
    found = []
    for lobe in lobes[:_MAX_EXTREMA]:
        if len(lobe) == 0:
            continue
        k = lobe[np.argmax(held[lobe[0]] * x[lobe])]
        if k == len(x) - 1 and lobe is lobes[-1]:
            break  # the signal ends inside this lobe: its extremum is not seen
        found.append(_local_extremum(t, oscillation, start + k, half_width, fit))
    return found


def _leading(extrema, threshold):
    """The extrema before the first one lost in the noise."""
    kept = []
    for e in extrema:
        if abs(e[1]) < threshold:
            break
        kept.append(e)
    return kept


def _final_level(extrema: list[tuple[float, float]], fallback: float) -> float:
    """Level the oscillation settles to, from three successive extrema (Aitken's Δ²).

    For a geometric decay p_k − x∞ = (−r)^k A, x∞ = (p0·p2 − p1²)/(p0 + p2 − 2p1) exactly; the
    tail mean is used when fewer than three extrema stand clear of the noise.
    """
    if len(extrema) < 3:
        return fallback
    p0, p1, p2 = (e[1] for e in extrema[:3])
    denom = p0 + p2 - 2.0 * p1
    return fallback if denom == 0 else (p0 * p2 - p1 * p1) / denom


def identify_response(t_s, displacement_m, force_N, uniform_time: bool = False) -> ResponseFeatures:
    """Features of one trial. ``uniform_time=True`` promises t_k = t_0 + k·dt (a simulated
    trial) and fits the extremum parabolas with cached pseudo-inverses: the same features to
    round-off, several times faster. The default fits each with ``np.polyfit``."""
    t = np.asarray(t_s, float)
    x = np.asarray(displacement_m, float)
    f = np.asarray(force_N, float)
    if t.ndim != 1 or x.shape != t.shape or f.shape != t.shape:
        raise InputError("identify_response: t_s, displacement_m and force_N must be 1-D and of equal length")
    if len(t) < 20 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
        raise InputError("displacement_m: need at least 20 finite samples")
    force_max = float(np.max(f))
    peak = int(np.argmax(x))
    dt = float(np.median(np.diff(t)))
    tail = x[int((1.0 - _TAIL_FRACTION) * len(x)):]
    noise = float(np.std(np.diff(tail)) / math.sqrt(2.0))
    # A window of ±2% of the time to the first peak (at least one sample) smooths noise
    # without flattening the extremum.
    half_width = max(1, int(0.02 * t[peak] / dt)) if noise > 0 else 1
    if uniform_time and not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0):
        raise InputError("t_s: uniform_time=True needs uniformly spaced samples")
    fit = _UniformParabola(dt) if uniform_time else _polyfit_parabola
    _, d0 = _local_extremum(t, x, peak, half_width, fit)
    if not (force_max > 0 and d0 > 0):
        raise InputError("force_N/displacement_m: no positive step response to identify")
    final = float(np.mean(tail))
    for _ in range(3):  # the extrema define the final level, which defines the extrema
        threshold = max(_NOISE_FACTOR * noise, _MIN_FRACTION * abs(d0 - final))
        kept = _leading(_extrema(t, x - final, peak, threshold, half_width, fit), threshold)
        final += _final_level(kept, 0.0)
    kept = _leading(_extrema(t, x - final, peak, threshold, half_width, fit), threshold)
    if len(kept) < 2:
        raise InputError("displacement_m: fewer than two oscillation extrema above the noise; cannot identify")
    times = np.array([e[0] for e in kept])
    log_amplitude = np.log(np.abs([e[1] for e in kept]))
    index = np.arange(len(kept))
    half_period = np.polyfit(index, times, 1)[0]
    decrement = -np.polyfit(index, log_amplitude, 1)[0]  # per half cycle
    damping_ratio = decrement / math.sqrt(math.pi**2 + decrement**2)
    wd_hz = 1.0 / (2.0 * half_period)
    wn_hz = wd_hz / math.sqrt(1.0 - damping_ratio**2)
    stiffness = force_max / d0
    mass = stiffness / (2.0 * math.pi * wn_hz) ** 2
    return ResponseFeatures(d0_m=float(d0), K_N_per_m=float(stiffness), M_kg=float(mass),
                            wn_Hz=float(wn_hz), wd_Hz=float(wd_hz),
                            damping_ratio=float(damping_ratio))
