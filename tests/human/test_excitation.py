"""Force profiles at T8 and the response to them."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.human import SUBJECTS, HumanTrunk, TrunkParameters, half_sine_force, step_force


def test_step_starts_at_rest_and_reaches_its_level_after_the_rise():
    t, f = step_force(120.0, duration_s=1.0, rise_time_s=0.02, fs_hz=2000.0)
    assert t[1] - t[0] == pytest.approx(5e-4) and t[-1] == pytest.approx(1.0)
    assert f[0] == 0.0 and np.all(np.diff(f) >= 0)
    assert np.all(f[t >= 0.02] == pytest.approx(120.0))
    assert f[np.searchsorted(t, 0.01)] == pytest.approx(60.0)  # raised cosine: half way at half the rise


def test_half_sine_peaks_at_mid_pulse_and_returns_to_zero():
    t, f = half_sine_force(90.0, pulse_s=0.2, duration_s=1.0)
    assert f.max() == pytest.approx(90.0) and t[np.argmax(f)] == pytest.approx(0.1)
    assert np.all(f[t > 0.2] == 0.0) and np.all(f >= 0)


def test_response_is_linear_in_the_force_without_effects():
    trunk = HumanTrunk(SUBJECTS["P1"], TrunkParameters(1.9, 0.3, 0.25))
    _, f = half_sine_force(50.0, duration_s=0.8)
    y1 = trunk.simulate(f).t8_displacement_m
    y2 = trunk.simulate(2.4 * f).t8_displacement_m
    assert np.allclose(y2, 2.4 * y1, rtol=0, atol=1e-15)
    # After a pulse the trunk returns to rest: damped free vibration decays.
    assert abs(y1[-1]) < 0.02 * np.max(np.abs(y1))


@pytest.mark.parametrize("kwargs", [{"duration_s": -1.0}, {"fs_hz": 0.0}, {"rise_time_s": -0.1}])
def test_bad_profiles_are_input_errors(kwargs):
    with pytest.raises(InputError):
        step_force(100.0, **kwargs)


def test_bad_force_arrays_are_input_errors():
    trunk = HumanTrunk(SUBJECTS["P1"])
    with pytest.raises(InputError, match="force_N"):
        trunk.simulate(np.array([0.0, np.nan, 1.0]))
    with pytest.raises(InputError, match="force_N"):
        trunk.simulate(np.zeros((2, 2, 5)))
