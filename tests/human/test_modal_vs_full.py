"""Modal Newmark (with its quasi-static residual) against full-space sparse Newmark at T8."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.human import SUBJECTS, HumanTrunk, TrunkParameters, step_force
from trunklab.datagen.human.newmark import full_space_newmark
from trunklab.datagen.human.reduced import ritz_modes
from trunklab.datagen.human.structure import trunk_modes

PARAMS = TrunkParameters(stiffness_scale=1.9, mass_scale=0.3, damping_ratio=0.25)


@pytest.fixture(scope="module")
def full_reference():
    t, force = step_force(100.0, duration_s=1.0)
    trunk = HumanTrunk(SUBJECTS["P1"], PARAMS, n_modes=20)
    s = trunk.structure
    alpha, beta = trunk.rayleigh_coefficients
    K, M = s.stiffness(PARAMS.stiffness_scale), s.mass(PARAMS.mass_scale)
    displacement = full_space_newmark(K, alpha * M + beta * K, M, s.t8_dof, force, t[1] - t[0])
    return force, displacement[:, s.t8_dof]


def test_twenty_modes_agree_in_relative_rms(full_reference):
    force, reference = full_reference
    modal = HumanTrunk(SUBJECTS["P1"], PARAMS, n_modes=20).simulate(force).t8_displacement_m
    rms = np.sqrt(np.mean((modal - reference) ** 2) / np.mean(reference**2))
    assert rms < 5e-3


def test_enough_modes_agree_pointwise_and_error_falls(full_reference):
    force, reference = full_reference
    errors = []
    for n_modes in (5, 20, 100):
        modal = HumanTrunk(SUBJECTS["P1"], PARAMS, n_modes=n_modes).simulate(force).t8_displacement_m
        errors.append(np.max(np.abs(modal - reference)) / np.max(np.abs(reference)))
    assert errors[-1] < 5e-3
    assert errors[0] > errors[1] > errors[2]


def test_node_output_contains_t8_headline():
    t, force = step_force(90.0, duration_s=0.3)
    trunk = HumanTrunk(SUBJECTS["P2"], PARAMS)
    response = trunk.simulate(force, keep_nodes=True)
    t8 = trunk.structure.topology.t8_node
    assert response.node_displacement_m.shape == (len(t), trunk.n_nodes, 3)
    assert np.allclose(response.node_displacement_m[:, t8, 1], response.t8_displacement_m, atol=1e-15)
    fixed = trunk.structure.topology.fixed_nodes
    assert np.all(response.node_displacement_m[:, fixed, :] == 0.0)


def test_ritz_modes_track_exact_modes_between_grid_scales():
    for scale in (0.5, 2.0, 6.0):
        ritz = ritz_modes(SUBJECTS["P1"], scale, 10)
        exact = trunk_modes(SUBJECTS["P1"], scale, 10)
        assert np.allclose(ritz.omega_rad_s, exact.omega_rad_s, rtol=2e-3)
        assert ritz.static_t8_stiffness_N_per_m == pytest.approx(exact.static_t8_stiffness_N_per_m, rel=1e-4)


def test_batch_equals_single_trials():
    t, a = step_force(90.0, duration_s=0.5)
    _, b = step_force(120.0, duration_s=0.5, rise_time_s=0.03)
    trunk = HumanTrunk(SUBJECTS["P1"], PARAMS)
    batch = trunk.simulate(np.stack([a, b])).t8_displacement_m
    assert np.allclose(batch[0], trunk.simulate(a).t8_displacement_m, rtol=0, atol=1e-15)
    assert np.allclose(batch[1], trunk.simulate(b).t8_displacement_m, rtol=0, atol=1e-15)
