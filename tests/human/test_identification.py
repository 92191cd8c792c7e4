"""Response identification on signals whose parameters are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.human import identify_response


def sdof_step(stiffness, natural_hz, damping_ratio, force=100.0, fs=2000.0, duration=2.0):
    t = np.arange(int(duration * fs) + 1) / fs
    wn = 2 * np.pi * natural_hz
    wd = wn * np.sqrt(1 - damping_ratio**2)
    x = force / stiffness * (1 - np.exp(-damping_ratio * wn * t) * (
        np.cos(wd * t) + damping_ratio / np.sqrt(1 - damping_ratio**2) * np.sin(wd * t)))
    return t, x, np.full_like(t, force)


@pytest.mark.parametrize("natural_hz, damping_ratio", [(2.7, 0.16), (3.8, 0.34), (3.0, 0.05)])
def test_recovers_d0_wd_and_damping_of_a_known_sdof(natural_hz, damping_ratio):
    k = 7000.0
    t, x, f = sdof_step(k, natural_hz, damping_ratio)
    features = identify_response(t, x, f)
    d0 = 100.0 / k * (1 + np.exp(-np.pi * damping_ratio / np.sqrt(1 - damping_ratio**2)))
    wd = natural_hz * np.sqrt(1 - damping_ratio**2)
    assert features.d0_m == pytest.approx(d0, rel=1e-2)
    assert features.wd_Hz == pytest.approx(wd, rel=1e-2)
    assert features.damping_ratio == pytest.approx(damping_ratio, rel=1e-2)
    assert features.wn_Hz == pytest.approx(natural_hz, rel=1e-2)
    assert features.K_N_per_m == pytest.approx(100.0 / d0, rel=1e-2)
    assert features.M_kg == pytest.approx(features.K_N_per_m / (2 * np.pi * features.wn_Hz) ** 2, rel=1e-12)


def test_laser_noise_keeps_parameters_within_a_few_percent():
    rng = np.random.default_rng(1)
    t, x, f = sdof_step(7000.0, 3.0, 0.25)
    noisy = x + rng.normal(scale=0.05e-3, size=x.shape)  # a 0.05 mm laser
    features = identify_response(t, noisy, f)
    assert features.wd_Hz == pytest.approx(3.0 * np.sqrt(1 - 0.25**2), rel=0.03)
    assert features.damping_ratio == pytest.approx(0.25, rel=0.08)


def test_a_flat_signal_is_an_input_error():
    t = np.linspace(0, 1, 200)
    with pytest.raises(InputError):
        identify_response(t, np.zeros_like(t), np.ones_like(t))
