"""Second-order response identification from a T8 step response, as the experiment does it.

Contract: :func:`identify_response` takes time (s), T8 displacement (m) and force (N) of one
trial, measured or simulated alike, and returns :class:`ResponseFeatures`:

- d0 = the overshoot (maximum displacement) and K = F_max/d0;
- ω_d from the spacing of the successive extrema of the oscillation about the final level
  (peaks and troughs, half a damped period apart);
- ε from the logarithmic decrement of those extrema, ζ = δ/√(π² + δ²) per half cycle;
- ω_n = ω_d/√(1−ε²) and M = K/ω_n² (ω_n in rad/s).

Extrema are located to sub-sample accuracy with a parabola through the three samples
around each; the decay is fitted by least squares over every extremum that stands clear of
the noise floor, so noisy signals use as many half cycles as they support.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from datagen.errors import InputError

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


def _parabolic_extremum(t: np.ndarray, y: np.ndarray, i: int) -> tuple[float, float]:
    if i <= 0 or i >= len(y) - 1:
        return float(t[i]), float(y[i])
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]
    denom = y0 - 2.0 * y1 + y2
    if denom == 0:
        return float(t[i]), float(y1)
    offset = 0.5 * (y0 - y2) / denom
    dt = t[i + 1] - t[i]
    return float(t[i] + offset * dt), float(y1 - 0.25 * (y0 - y2) * offset)


def _extrema(t: np.ndarray, oscillation: np.ndarray, start: int) -> list[tuple[float, float]]:
    """Alternating extrema (time, value) of ``oscillation`` from index ``start`` on."""
    found = [_parabolic_extremum(t, oscillation, start)]
    sign = np.sign(oscillation[start])
    i = start
    while len(found) < _MAX_EXTREMA:
        # The next extremum of opposite sign: after the next zero crossing, the extreme value
        # before the crossing after it.
        rest = np.flatnonzero(np.sign(oscillation[i:]) == -sign)
        if len(rest) == 0:
            break
        j0 = i + rest[0]
        back = np.flatnonzero(np.sign(oscillation[j0:]) == sign)
        j1 = j0 + back[0] if len(back) else len(oscillation)
        segment = oscillation[j0:j1]
        k = j0 + int(np.argmax(-sign * segment))
        if k >= len(oscillation) - 1:
            break
        found.append(_parabolic_extremum(t, oscillation, k))
        sign, i = -sign, k
    return found


def identify_response(t_s, displacement_m, force_N) -> ResponseFeatures:
    t = np.asarray(t_s, float)
    x = np.asarray(displacement_m, float)
    f = np.asarray(force_N, float)
    if t.ndim != 1 or x.shape != t.shape or f.shape != t.shape:
        raise InputError("identify_response: t_s, displacement_m and force_N must be 1-D and of equal length")
    if len(t) < 20 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
        raise InputError("displacement_m: need at least 20 finite samples")
    force_max = float(np.max(f))
    peak = int(np.argmax(x))
    _, d0 = _parabolic_extremum(t, x, peak)
    if not (force_max > 0 and d0 > 0):
        raise InputError("force_N/displacement_m: no positive step response to identify")
    tail = x[int((1.0 - _TAIL_FRACTION) * len(x)):]
    final = float(np.mean(tail))
    noise = float(np.std(np.diff(tail)) / math.sqrt(2.0))
    extrema = _extrema(t, x - final, peak)
    threshold = max(_NOISE_FACTOR * noise, _MIN_FRACTION * abs(extrema[0][1]))
    kept = [extrema[0]]
    for e in extrema[1:]:
        if abs(e[1]) < threshold:
            break
        kept.append(e)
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
