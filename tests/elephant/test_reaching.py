"""Eqs. 15-16: the convex interpolation of segment shapes at 100 Hz, and the minimum-jerk blend."""

import numpy as np
import pytest

from trunklab.datagen.elephant import interpolate_shapes
from trunklab.datagen.elephant.reaching import minimum_jerk
from trunklab.datagen.errors import InputError


def test_convex_interpolation():
    k_in, k_fin = np.full(9, 10.0), np.linspace(20, 80, 9)
    l_in, l_fin = np.full(9, 0.2), np.full(9, 0.23)
    t, K, L = interpolate_shapes(k_in, k_fin, l_in, l_fin, 1.5)
    assert t.size == 150 and t[1] - t[0] == pytest.approx(0.01) and t[-1] < 1.5
    assert K[0] == pytest.approx(k_in) and L[0] == pytest.approx(l_in)
    j = 90  # t = 0.9 s: weights (T - t)/T = 0.4 and t/T = 0.6
    assert K[j] == pytest.approx(0.4 * k_in + 0.6 * k_fin)
    assert np.all(np.diff(L, axis=0) > 0)  # monotone towards the final shape


def test_minimum_jerk_boundary_conditions():
    tau = np.linspace(0, 1, 2001)
    s = minimum_jerk(tau)
    v, a = np.gradient(s, tau), np.gradient(np.gradient(s, tau), tau)
    assert s[0] == 0 and s[-1] == 1 and s[1000] == pytest.approx(0.5)
    assert abs(v[0]) < 1e-3 and abs(v[-1]) < 1e-3 and abs(a[1]) < 0.05 and abs(a[-2]) < 0.05


def test_bad_duration():
    with pytest.raises(InputError):
        interpolate_shapes([1.0], [2.0], [0.2], [0.2], 0.0)
