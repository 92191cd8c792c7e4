"""The compiled batch kernel against the readable reference :func:`rods.accelerations`:
damping, drag, gravity, per-member rod parameters and the hydrostatic term, and each batch
member independent of the others."""

import numpy as np
import pytest

from trunklab.datagen.effects.base import make_effect
from trunklab.datagen.elephant import ElephantTrunk
from trunklab.datagen.elephant.kernel import BatchKernel
from trunklab.datagen.elephant.rods import accelerations


def _state(trunk, batch, seed=0):
    rng = np.random.default_rng(seed)
    s = trunk.rod_system
    x = np.repeat(trunk.rest_positions_m[:, :, None], batch, axis=2)
    x = np.ascontiguousarray(x + 2e-3 * rng.standard_normal(x.shape))
    v = np.ascontiguousarray(0.2 * rng.standard_normal(x.shape))
    active = np.ascontiguousarray(rng.uniform(0.0, 20.0, (s.n_rods, batch)))
    return x, v, active


@pytest.mark.parametrize("effects", [
    (),
    (make_effect("tissue_viscosity", 0.01, model="elephant"),),
    (make_effect("hydrostatic_pressure", 1.0, model="elephant"),),
])
def test_kernel_matches_reference_accelerations(effects):
    trunk = ElephantTrunk(effects=effects)
    x, v, active = _state(trunk, 7)
    expected = accelerations(trunk.rod_system, x, v, active)
    got = BatchKernel(trunk.rod_system, 7)(x, v, active)
    scale = np.abs(expected).max()
    assert scale > 1.0  # the state is loaded: rods stretched, tensed and moving
    assert np.abs(got - expected).max() <= 1e-12 * scale
    assert np.all(got[trunk.rod_system.fixed] == 0.0)


def test_per_member_parameters_match_separate_trunks():
    trunks = [ElephantTrunk(), ElephantTrunk(effects=(make_effect("stiffness_gradient", 0.4),)),
              ElephantTrunk(effects=(make_effect("tissue_viscosity", 0.005, model="elephant"),))]
    x, v, active = _state(trunks[0], 3, seed=1)
    per_member = (np.stack([t.rod_stiffness_N_m for t in trunks], axis=1),
                  np.stack([t.rod_damping_N_s_m for t in trunks], axis=1))
    got = BatchKernel(trunks[0].rod_system, 3, per_member)(x, v, active)
    for b, t in enumerate(trunks):
        expected = accelerations(t.rod_system, x[:, :, b], v[:, :, b], active[:, b])
        assert np.abs(got[:, :, b] - expected).max() <= 1e-12 * np.abs(expected).max()


def test_a_member_does_not_depend_on_its_batch():
    # Widths 1 and 5 run the scalar loops, 24 and 40 the vectorised ones (padded_batch).
    trunk = ElephantTrunk(effects=(make_effect("tissue_viscosity", 0.01, model="elephant"),))
    x, v, active = _state(trunk, 40, seed=2)
    kernel = BatchKernel(trunk.rod_system, 40)
    whole = kernel(x, v, active).copy()
    for width in (1, 5, 24):
        cut = slice(3, 3 + width)
        part = BatchKernel(trunk.rod_system, width)(
            np.ascontiguousarray(x[:, :, cut]), np.ascontiguousarray(v[:, :, cut]),
            np.ascontiguousarray(active[:, cut]))
        assert np.array_equal(part, whole[:, :, cut])


def test_advance_takes_the_reference_verlet_steps():
    trunk = ElephantTrunk(effects=(make_effect("tissue_viscosity", 0.002, model="elephant"),))
    system = trunk.rod_system
    x, v, active = _state(trunk, 3, seed=3)
    v *= 0.0
    dt = 2e-5
    x_start, xr, vr = x.copy(), x.copy(), v.copy()
    kernel = BatchKernel(system, 3)
    acc = kernel.advance(x, v, kernel(x, v, active), active, 50, dt)
    a = accelerations(system, xr, vr, active)
    for _ in range(50):  # kick-drift-kick with the half-step velocity in the damping
        vr = vr + 0.5 * dt * a
        xr = xr + dt * vr
        a = accelerations(system, xr, vr, active)
        vr = vr + 0.5 * dt * a
    assert np.abs(xr - x_start).max() > 1e-6  # it moved
    assert np.abs(x - xr).max() <= 1e-12
    assert np.abs(v - vr).max() <= 1e-9 * np.abs(vr).max()
    assert np.abs(acc - a).max() <= 1e-10 * np.abs(a).max()
