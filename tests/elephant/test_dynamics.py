"""Batched integrator: agreement with solve_ivp RK45, energy without damping, second-order
convergence, and independence of each trajectory from the rest of its batch."""

import numpy as np
import pytest

from trunklab.datagen.elephant import ElephantTrunk, simulate_batch, static_equilibrium
from trunklab.datagen.elephant.dynamics import default_time_step
from trunklab.datagen.elephant.reference import simulate_reference
from trunklab.datagen.elephant.rods import mechanical_energy
from trunklab.datagen.elephant.synthetic import reaching_programme


@pytest.fixture(scope="module")
def trunk():
    return ElephantTrunk()


@pytest.fixture(scope="module")
def reach(trunk):
    rng = np.random.default_rng(7)
    return reaching_programme(rng, trunk, "BE", 0.3)[None]


def test_batched_matches_solve_ivp_at_tip(trunk, reach):
    fast = simulate_batch(trunk, reach, 0.3)
    _, ref = simulate_reference(trunk, trunk.rod_tensions(reach[0]), 0.3, fast.positions_m[0, 0])
    gap = np.linalg.norm(ref[:, -1] - fast.positions_m[0, :, -1], axis=-1)
    assert gap.max() < 1e-3
    assert np.linalg.norm(fast.positions_m[0, -1, -1] - fast.positions_m[0, 0, -1]) > 5e-3  # it moved


def _release():
    """Undamped trunk released from the equilibrium of other (constant) forces."""
    trunk = ElephantTrunk().without_damping()
    start, hold = np.zeros((9, 3)), np.zeros((9, 3))
    start[:, 1] = 2000.0
    hold[:, 0], hold[:, 1], hold[:, 2] = 1500.0, 2000.0, 500.0
    x0 = static_equilibrium(trunk.rod_system, trunk.rod_tensions(start), rest_positions_m=trunk.rest_positions_m)
    return trunk, hold, x0


def test_second_order_convergence_without_damping():
    # Verlet is second order; the explicit damping term (half-step velocity) is first order,
    # so the order is checked undamped, in the asymptotic range dt/2 .. dt/8 (at the
    # stability-limited default step the fastest rod modes are not yet resolved).
    trunk, hold, x0 = _release()
    dt = default_time_step(trunk)
    tips = {f: simulate_batch(trunk, hold[None, None], 0.2, dt_s=dt / f, initial_positions_m=x0)
            .positions_m[0, :, -1] for f in (2, 4, 8, 32)}
    errors = [np.abs(tips[f] - tips[32]).max() for f in (2, 4, 8)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.6) and np.all(orders < 2.6)


def test_energy_drift_without_damping():
    trunk, hold, x0 = _release()
    system = trunk.rod_system
    tension = trunk.rod_tensions(hold)
    x_eq = static_equilibrium(system, tension, rest_positions_m=trunk.rest_positions_m)
    e_eq = mechanical_energy(system, x_eq, np.zeros_like(x_eq), tension)
    traj = simulate_batch(trunk, hold[None, None], 2.0, initial_positions_m=x0)
    x = np.transpose(traj.positions_m[0], (1, 2, 0))
    v = np.transpose(traj.velocities_m_s[0], (1, 2, 0))
    energy = mechanical_energy(system, x, v, tension[:, None])
    free_energy = energy[0] - e_eq  # what the release puts into motion
    assert free_energy > 10.0
    # Secular drift: mean energy over the last 0.2 s against the first 0.2 s.
    drift = abs(energy[-20:].mean() - energy[:20].mean()) / free_energy
    assert drift < 1e-3
    # Verlet's bounded fluctuation shrinks as dt^2.
    traj2 = simulate_batch(trunk, hold[None, None], 0.5, dt_s=traj.dt_s / 2, initial_positions_m=x0)
    e2 = mechanical_energy(system, np.transpose(traj2.positions_m[0], (1, 2, 0)),
                           np.transpose(traj2.velocities_m_s[0], (1, 2, 0)), tension[:, None])
    e1 = energy[: e2.size]
    assert np.abs(e1 - e1[0]).max() / np.abs(e2 - e2[0]).max() > 2.5


def test_batch_members_are_independent(trunk, reach):
    rest = np.zeros_like(reach)
    rest[..., 1] = reach[0, 0, :, 1]
    batch = simulate_batch(trunk, np.concatenate([rest, reach, 2 * rest]), 0.1)
    alone = simulate_batch(trunk, reach, 0.1)
    assert np.array_equal(batch.positions_m[1], alone.positions_m[0])


def test_batch_of_different_trunks_matches_separate_runs(reach):
    from trunklab.datagen.effects.base import make_effect

    soft = ElephantTrunk(effects=(make_effect("stiffness_gradient", 0.3),))
    stiff = ElephantTrunk()
    dt = min(default_time_step(soft), default_time_step(stiff))
    both = simulate_batch([stiff, soft], np.repeat(reach, 2, axis=0), 0.1, dt_s=dt)
    for b, trunk in enumerate((stiff, soft)):
        alone = simulate_batch(trunk, reach, 0.1, dt_s=dt)
        assert np.allclose(both.positions_m[b], alone.positions_m[0], atol=1e-12)


def test_a_padded_batch_matches_separate_runs(reach):
    # 13 members run padded to 24 (kernel.padded_batch), each on its own trunk and programme.
    from trunklab.datagen.effects.base import make_effect
    from trunklab.datagen.elephant.kernel import padded_batch

    assert padded_batch(13) == 24
    trunks = [ElephantTrunk(effects=(make_effect("stiffness_gradient", 0.03 * k),)) for k in range(13)]
    programmes = reach * np.linspace(0.5, 1.5, 13)[:, None, None, None]
    dt = min(default_time_step(t) for t in trunks)
    batch = simulate_batch(trunks, programmes, 0.05, dt_s=dt)
    assert batch.positions_m.shape[0] == 13
    for b in (0, 6, 12):
        alone = simulate_batch(trunks[b], programmes[b:b + 1], 0.05, dt_s=dt)
        assert np.array_equal(batch.positions_m[b], alone.positions_m[0])
        assert np.array_equal(batch.active_tension_N[b], alone.active_tension_N[0])


def test_positions_alone_are_the_same_numbers(trunk, reach):
    # record_velocities=False drops one recorded array and changes nothing else; the
    # recorded tension at record r (every 10 ms) is the control that starts there.
    full = simulate_batch(trunk, reach, 0.05)
    lean = simulate_batch(trunk, reach, 0.05, record_velocities=False)
    assert lean.velocities_m_s is None
    assert np.array_equal(lean.positions_m, full.positions_m)
    assert np.array_equal(lean.active_tension_N, trunk.rod_tensions(reach)[:, :6])
