"""Reaching movements: the paper's convex interpolation of segment shapes (Eqs. 15-16).

Contract: :func:`interpolate_shapes` takes initial and final per-segment curvature (deg/m)
and length (m) and a duration T, and returns the shapes at t_j = j / f_s for
0 <= j < T f_s (f_s = 100 Hz): K(t_j) = K_in (T - t_j)/T + K_fin t_j/T, the same for L.
:func:`minimum_jerk` is the smooth 0 -> 1 blend the synthetic force programmes use.
"""

from __future__ import annotations

import math

import numpy as np

from trunklab.datagen.errors import InputError

SAMPLING_HZ = 100.0


def interpolate_shapes(curvature_in_deg_m, curvature_fin_deg_m, length_in_m, length_fin_m,
                       duration_s: float, sampling_hz: float = SAMPLING_HZ):
    """(t_s (n,), curvature (n, n_seg) deg/m, length (n, n_seg) m) by Eqs. 15-16."""
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration_s must be > 0, got {duration_s!r}")
    k_in, k_fin = np.asarray(curvature_in_deg_m, float), np.asarray(curvature_fin_deg_m, float)
    l_in, l_fin = np.asarray(length_in_m, float), np.asarray(length_fin_m, float)
    if not (k_in.shape == k_fin.shape == l_in.shape == l_fin.shape):
        raise InputError("initial and final curvature and length must have one shape per segment")
    n = int(math.floor(duration_s * sampling_hz + 1e-9))
    t = np.arange(n) / sampling_hz
    w_fin = (t / duration_s)[:, None]
    return t, k_in * (1.0 - w_fin) + k_fin * w_fin, l_in * (1.0 - w_fin) + l_fin * w_fin


def minimum_jerk(tau: np.ndarray) -> np.ndarray:
    """10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1], clipped outside (zero velocity and
    acceleration at both ends, the classic smooth reaching profile of Flash & Hogan)."""
    u = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
