"""The population reduced basis against the exact sparse eigen-solve, inside its box.

Tolerances: the sweeps' fast path must keep the T8 step response within 1e-3 relative RMS
and the natural frequency within 0.1 %, well under the 20-mode truncation error of the
model itself (5e-3 against full-space Newmark, ``test_modal_vs_full.py``). Checked at the
box's corners and at random subjects drawn the way the shipped sweeps draw them.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from trunklab.datagen.human import Anthropometry, HumanTrunk, TrunkParameters, identify_response, step_force
from trunklab.datagen.human.population_basis import BOX, ReducedBasisModes, reduced_modes
from trunklab.datagen.human.structure import trunk_modes


def _person(height_cm, bmi, sex="male"):
    return Anthropometry(35.0, bmi * (height_cm / 100.0) ** 2, height_cm, sex)


def _subjects():
    corners = [(_person(h, b), s) for h, b, s in itertools.product(*BOX.values())]
    rng = np.random.default_rng(20261214)
    drawn = [(_person(rng.normal(175.5, 7.0), rng.uniform(17.5, 32.0)), 1.8 * np.exp(rng.normal(0, 0.3)))
             for _ in range(6)]
    return corners[::3] + drawn + [(_person(165.0, 21.0, "female"), 1.5)]


SUBJECTS = _subjects()


@pytest.mark.parametrize("person, stiffness_scale", SUBJECTS)
def test_frequencies_and_static_stiffness(person, stiffness_scale):
    reduced = reduced_modes(person, stiffness_scale, 20)
    exact = trunk_modes(person, stiffness_scale, 20)
    t8 = ReducedBasisModes().t8_dof(person)
    # Ritz values are upper bounds of the exact eigenvalues (Courant–Fischer).
    assert np.all(reduced.omega_rad_s >= exact.omega_rad_s * (1 - 1e-12))
    share = exact.shapes[t8] ** 2 / exact.omega_rad_s**2 * exact.static_t8_stiffness_N_per_m
    matters = share >= 0.01
    assert np.max(np.abs(reduced.omega_rad_s / exact.omega_rad_s - 1)[matters]) < 1e-3
    assert reduced.static_t8_stiffness_N_per_m == pytest.approx(exact.static_t8_stiffness_N_per_m, rel=1e-6)


@pytest.mark.parametrize("person, stiffness_scale", SUBJECTS[::2])
def test_t8_response_and_identified_features(person, stiffness_scale):
    t, force = step_force(100.0, 2.0, 0.01, 2000.0)
    params = TrunkParameters(stiffness_scale, 0.35, 0.25)
    exact = HumanTrunk(person, params).simulate(force).t8_displacement_m
    fast = HumanTrunk(person, params, modal_solver=ReducedBasisModes()).simulate(force).t8_displacement_m
    assert np.sqrt(np.mean((fast - exact) ** 2) / np.mean(exact**2)) < 1e-3
    a, b = identify_response(t, exact, force), identify_response(t, fast, force)
    assert b.wn_Hz == pytest.approx(a.wn_Hz, rel=1e-3)
    assert b.K_N_per_m == pytest.approx(a.K_N_per_m, rel=1e-3)


def test_outside_the_box_falls_back_to_the_exact_solve():
    person = _person(125.0, 18.0)  # a child's height: outside BOX
    assert reduced_modes(person, 1.8, 20) is None
    trunk = HumanTrunk(person, TrunkParameters(1.8, 0.35, 0.25), modal_solver=ReducedBasisModes())
    exact = trunk_modes(person, 1.8, 20)
    assert np.array_equal(trunk.modes.omega_rad_s, exact.scaled(0.35).omega_rad_s)
    assert reduced_modes(_person(175.0, 23.0), 1.8, 21) is None  # more modes than the basis holds


def test_node_output_of_the_fast_path_contains_t8():
    t, force = step_force(90.0, duration_s=0.3)
    trunk = HumanTrunk(_person(180.0, 24.0), TrunkParameters(2.0, 0.4, 0.2), modal_solver=ReducedBasisModes())
    response = trunk.simulate(force, keep_nodes=True)
    t8 = trunk.structure.topology.t8_node
    assert np.allclose(response.node_displacement_m[:, t8, 1], response.t8_displacement_m, atol=1e-15)


def test_basis_bits_do_not_depend_on_the_callers_blas_threads_or_the_disk_cache(tmp_path, monkeypatch):
    # Pool workers inherit a basis built in the parent, Dask workers build their own inside
    # a single-threaded shard or load it from disk: the data is engine-independent only if
    # all of these are the same bits.
    from threadpoolctl import threadpool_limits

    from trunklab.datagen.human import basis_cache
    from trunklab.datagen.human.population_basis import population_basis

    monkeypatch.setenv("TRUNKLAB_CACHE_DIR", str(tmp_path))
    assert basis_cache.load("male") is None
    with threadpool_limits(limits=2, user_api="blas"):
        built = population_basis.__wrapped__("male")  # builds, then stores
    loaded = population_basis.__wrapped__("male")
    assert basis_cache.load("male") is not None
    for name in ("modal", "modal_terms", "static", "static_terms"):
        assert np.array_equal(getattr(built, name), getattr(loaded, name)), name
        assert np.array_equal(getattr(built, name), getattr(population_basis("male"), name)), name
