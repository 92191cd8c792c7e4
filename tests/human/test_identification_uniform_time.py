"""``identify_response(..., uniform_time=True)`` against the default ``np.polyfit`` path.

Both solve the same least-squares parabola per extremum, so the features must agree to
round-off (1e-9 relative leaves room for a different summation order, and nothing else),
on clean and noisy closed-form SDOF steps; and against the closed form itself.
"""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.human import identify_response


def _sdof_step(natural_hz, damping_ratio, stiffness=7000.0, force=100.0, fs=2000.0, duration=2.0):
    t = np.arange(int(duration * fs)) / fs
    wn = 2 * np.pi * natural_hz
    root = np.sqrt(1 - damping_ratio**2)
    x = force / stiffness * (1 - np.exp(-damping_ratio * wn * t) * (
        np.cos(wn * root * t) + damping_ratio / root * np.sin(wn * root * t)))
    return t, x, np.full_like(t, force)


@pytest.mark.parametrize("natural_hz, damping_ratio, noise_m", [(2.7, 0.16, 0.0), (3.8, 0.34, 0.0),
                                                               (3.0, 0.25, 5e-5)])
def test_uniform_time_gives_the_polyfit_features(natural_hz, damping_ratio, noise_m):
    t, x, f = _sdof_step(natural_hz, damping_ratio)
    x = x + np.random.default_rng(3).normal(scale=noise_m, size=x.shape) if noise_m else x
    slow = identify_response(t, x, f).as_dict()
    fast = identify_response(t, x, f, uniform_time=True).as_dict()
    for key in slow:
        assert fast[key] == pytest.approx(slow[key], rel=1e-9), key
    if not noise_m:
        assert fast["wn_Hz"] == pytest.approx(natural_hz, rel=1e-2)
        assert fast["damping_ratio"] == pytest.approx(damping_ratio, rel=1e-2)


def test_uniform_time_refuses_a_non_uniform_clock():
    t, x, f = _sdof_step(3.0, 0.2)
    t = t.copy()
    t[100:] += 1e-4
    with pytest.raises(InputError, match="uniform"):
        identify_response(t, x, f, uniform_time=True)
