"""The statics' compiled forces and tangent: bit-equal to the readable reference in
``rods.py``, and the tangent equal to central differences of the forces."""

import numpy as np
import pytest

from trunklab.datagen.effects.base import make_effect
from trunklab.datagen.elephant import ElephantTrunk
from trunklab.datagen.elephant.rods import internal_forces, tangent_stiffness
from trunklab.datagen.elephant.static_kernel import rod_forces, rod_tangent

EFFECTS = [(), (make_effect("stiffness_gradient", 0.4),),
           (make_effect("hydrostatic_pressure", 1.0, model="elephant"),)]


def _loaded(trunk, seed):
    rng = np.random.default_rng(seed)
    x = trunk.rest_positions_m + 2e-3 * rng.standard_normal(trunk.rest_positions_m.shape)
    return x, rng.uniform(0.0, 20.0, trunk.rod_system.n_rods)


@pytest.mark.parametrize("effects", EFFECTS)
@pytest.mark.parametrize("with_active", [False, True])
def test_bit_equal_to_reference(effects, with_active):
    trunk = ElephantTrunk(effects=effects)
    x, active = _loaded(trunk, 0)
    active = active if with_active else None
    system = trunk.rod_system
    assert np.array_equal(rod_forces(system, x, active), internal_forces(system, x, None, active)[0])
    assert np.array_equal(rod_tangent(system, x, active), tangent_stiffness(system, x, active))


def test_tangent_is_the_derivative_of_the_forces():
    trunk = ElephantTrunk()
    x, active = _loaded(trunk, 1)
    system = trunk.rod_system
    K = rod_tangent(system, x, active)
    h = 1e-7
    columns = []
    for n in range(x.size):
        e = np.zeros(x.size)
        e[n] = h
        plus = rod_forces(system, x + e.reshape(x.shape), active)
        minus = rod_forces(system, x - e.reshape(x.shape), active)
        columns.append(-(plus - minus).reshape(-1) / (2 * h))
    numeric = np.stack(columns, axis=1)
    assert np.abs(K - numeric).max() <= 1e-5 * np.abs(K).max()
    assert np.abs(K - K.T).max() <= 1e-9 * np.abs(K).max()
