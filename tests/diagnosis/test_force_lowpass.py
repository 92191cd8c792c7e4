"""The low-pass that cleans the measured force before it drives the human model, against
the closed-form response of a digital (bilinear) 4th-order Butterworth filter: zero-phase
filtering squares its magnitude 1 / sqrt(1 + (tan(pi f / fs) / tan(pi fc / fs))^8) and adds
no lag."""

import numpy as np
import pytest

from trunklab.datagen.diagnosis.human_model import FORCE_LOWPASS_HZ, _usable_cutoff, lowpass


def _gain_and_lag(frequency_hz: float, fs_hz: float = 2000.0):
    t = np.arange(int(4 * fs_hz)) / fs_hz
    x = np.sin(2 * np.pi * frequency_hz * t)
    y = lowpass(x, FORCE_LOWPASS_HZ, 1.0 / fs_hz)
    core = slice(len(t) // 4, 3 * len(t) // 4)  # away from the ends
    basis = np.stack([np.sin(2 * np.pi * frequency_hz * t), np.cos(2 * np.pi * frequency_hz * t)], 1)[core]
    a, b = np.linalg.lstsq(basis, y[core], rcond=None)[0]
    return np.hypot(a, b), np.arctan2(b, a)


@pytest.mark.parametrize("frequency_hz", [2.0, 10.0, 40.0, 120.0])
def test_gain_is_the_squared_butterworth_magnitude_with_no_phase(frequency_hz):
    gain, phase = _gain_and_lag(frequency_hz)
    warped = np.tan(np.pi * frequency_hz / 2000.0) / np.tan(np.pi * FORCE_LOWPASS_HZ / 2000.0)
    expected = 1.0 / (1.0 + warped**8)
    assert gain == pytest.approx(expected, rel=1e-3, abs=1e-6)
    if expected > 1e-3:
        assert abs(phase) < 1e-3


def test_trunk_band_passes_and_short_or_slow_records_are_left_alone():
    # The trunk's modes (0.5-10 Hz) pass to better than 2e-5.
    assert _gain_and_lag(10.0)[0] == pytest.approx(1.0, abs=2e-5)
    short = np.random.default_rng(0).normal(size=40)
    assert np.array_equal(lowpass(short, FORCE_LOWPASS_HZ, 1e-3), short)
    # At 80 Hz sampling a 40 Hz cutoff removes nothing: no filter is applied.
    assert _usable_cutoff(FORCE_LOWPASS_HZ, 1.0 / 80.0) is None
    assert _usable_cutoff(FORCE_LOWPASS_HZ, 1.0 / 500.0) == FORCE_LOWPASS_HZ
