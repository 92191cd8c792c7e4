"""Hydrostatic bulk term: segment volumes equal the kinematic volume, forces are minus the
energy gradient (finite differences), energy is conserved undamped, and a larger bulk
modulus preserves volume better under radial contraction."""

import numpy as np
import pytest

from trunklab.datagen.effects.base import make_effect
from trunklab.datagen.elephant import ElephantTrunk, simulate_batch, static_equilibrium
from trunklab.datagen.elephant.hydrostatics import (build_segment_volumes, bulk_energy, pressure_forces,
                                           segment_volumes)
from trunklab.datagen.elephant.kinematics import trunk_volume
from trunklab.datagen.elephant.rods import mechanical_energy
from trunklab.datagen.elephant.synthetic import muscle_areas_m2


@pytest.fixture(scope="module")
def perturbed():
    trunk = ElephantTrunk()
    x = trunk.rest_positions_m + 0.01 * np.random.default_rng(0).normal(size=(50, 3))
    return trunk, build_segment_volumes(trunk.rest_positions_m, 2e6), x


def test_volumes_match_kinematics(perturbed):
    trunk, sv, x = perturbed
    assert segment_volumes(sv, x).sum() == pytest.approx(trunk_volume(x), rel=1e-12)
    assert sv.rest_volume_m3.sum() == pytest.approx(trunk_volume(trunk.rest_positions_m), rel=1e-12)


def test_forces_are_minus_energy_gradient(perturbed):
    _, sv, x = perturbed
    forces = pressure_forces(sv, x)
    eps = 1e-7
    for node in (7, 23, 48):
        for axis in range(3):
            up, down = x.copy(), x.copy()
            up[node, axis] += eps
            down[node, axis] -= eps
            fd = -(bulk_energy(sv, up) - bulk_energy(sv, down)) / (2 * eps)
            assert forces[node, axis] == pytest.approx(fd, rel=1e-5, abs=1e-6)
    batched = pressure_forces(sv, np.stack([x, x], axis=-1))
    assert np.allclose(batched[..., 1], forces)


def test_energy_conserved_with_bulk_term():
    trunk = ElephantTrunk(effects=(make_effect("hydrostatic_pressure", 1.0),)).without_damping()
    a_long, a_rad = muscle_areas_m2(trunk)
    start = np.stack([np.zeros(9), 120e3 * a_long, 20e3 * a_rad], axis=-1)
    hold = np.stack([80e3 * a_long, 120e3 * a_long, 150e3 * a_rad], axis=-1)
    system = trunk.rod_system
    tension = trunk.rod_tensions(hold)
    x0 = static_equilibrium(system, trunk.rod_tensions(start), rest_positions_m=trunk.rest_positions_m)
    x_eq = static_equilibrium(system, tension, rest_positions_m=trunk.rest_positions_m)
    e_eq = mechanical_energy(system, x_eq, np.zeros_like(x_eq), tension)
    # Half the default step: the drift at the default step is ~0.1 %, right at the bound.
    traj = simulate_batch(trunk, hold[None, None], 1.0, initial_positions_m=x0, dt_s=0.625e-3)
    energy = mechanical_energy(system, np.transpose(traj.positions_m[0], (1, 2, 0)),
                               np.transpose(traj.velocities_m_s[0], (1, 2, 0)), tension[:, None])
    drift = abs(energy[-20:].mean() - energy[:20].mean()) / (energy[0] - e_eq)
    assert drift < 1e-3


def test_bulk_modulus_preserves_volume():
    changes = []
    for strength in (0.0, 1.0, 5.0):
        trunk = ElephantTrunk(effects=(make_effect("hydrostatic_pressure", strength),))
        a_long, a_rad = muscle_areas_m2(trunk)
        radial = np.stack([np.zeros(9), 5e3 * a_long, 250e3 * a_rad], axis=-1)
        x = static_equilibrium(trunk.rod_system, trunk.rod_tensions(radial), rest_positions_m=trunk.rest_positions_m)
        changes.append(abs(trunk_volume(x) / trunk_volume(trunk.rest_positions_m) - 1))
    assert changes[0] > changes[1] > changes[2]
    assert changes[2] < 0.25 * changes[0]
