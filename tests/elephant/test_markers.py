"""Dorsal markers: exact centre reconstruction without noise, and an error that scales with
the marker noise (the fitted ellipse extrapolates from the dorsal arc)."""

import numpy as np
import pytest

from trunklab.datagen.elephant import ElephantTrunk, static_equilibrium
from trunklab.datagen.elephant.markers import reconstruct_centres, synthesise_dorsal_markers
from trunklab.datagen.errors import InputError


@pytest.fixture(scope="module")
def bent():
    trunk = ElephantTrunk()
    f = np.zeros((9, 3))
    f[:, 0], f[:, 1] = 300.0, 400.0
    x = static_equilibrium(trunk.rod_system, trunk.rod_tensions(f), rest_positions_m=trunk.rest_positions_m)
    return trunk, x[None]


def test_exact_without_noise(bent):
    trunk, x = bent
    centres = reconstruct_centres(synthesise_dorsal_markers(x, trunk))
    assert np.abs(centres - x[:, ::5]).max() < 1e-9


def test_error_scales_with_noise(bent):
    trunk, x = bent
    frames = np.repeat(x, 20, axis=0)
    rms = []
    for noise in (1e-4, 1e-3):
        m = synthesise_dorsal_markers(frames, trunk, noise, np.random.default_rng(1))
        rms.append(np.sqrt(np.mean((reconstruct_centres(m) - frames[:, ::5]) ** 2)))
    assert 5 < rms[1] / rms[0] < 20  # linear in the noise, within sampling scatter
    assert rms[0] > 1e-4 / 3


def test_rejects_too_few_markers(bent):
    trunk, x = bent
    with pytest.raises(InputError):
        reconstruct_centres(synthesise_dorsal_markers(x, trunk, n_markers=4))
