"""Contract and physics of the human effects, run over every registered human effect."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.effects import effect_names, make_effect
from trunklab.datagen.human import SUBJECTS, HumanTrunk, TrunkParameters, identify_response, step_force
from trunklab.datagen.human.nonlinear import modal_newmark_t8_nonlinear

PARAMS = TrunkParameters(stiffness_scale=1.9, mass_scale=0.35, damping_ratio=0.2)
NAMES = effect_names("human")


def response(effects=(), force_max=100.0, duration=1.0):
    t, force = step_force(force_max, duration_s=duration)
    return t, force, HumanTrunk(SUBJECTS["P1"], PARAMS, effects=effects).simulate(force).t8_displacement_m


def test_the_three_required_effects_are_registered():
    assert {"stiffness_softening", "quadratic_damping", "coulomb_friction"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_strength_zero_is_the_baseline_exactly(name):
    _, _, baseline = response()
    _, _, null = response((make_effect(name, 0.0),))
    assert np.array_equal(null, baseline)


def test_nonlinear_loop_without_force_equals_the_linear_filter():
    trunk = HumanTrunk(SUBJECTS["P1"], PARAMS)
    t, force = step_force(100.0, duration_s=1.0)
    phi = trunk.modes.shapes[trunk.structure.t8_dof]
    zero = lambda u, v: (np.zeros_like(u), np.zeros_like(u), np.zeros_like(u))  # noqa: E731
    q, net = modal_newmark_t8_nonlinear(trunk.modes.omega_rad_s, trunk.modal_damping_ratios, phi,
                                        force[None, :], t[1], zero, trunk.residual_flexibility)
    loop = phi @ q[0] + trunk.residual_flexibility * net[0]
    linear = trunk.simulate(force).t8_displacement_m
    assert np.max(np.abs(loop - linear)) < 1e-10 * np.max(np.abs(linear))


@pytest.mark.parametrize("name", NAMES)
def test_response_is_continuous_in_strength_and_visible_at_typical(name):
    cls = type(make_effect(name, 0.0))
    _, _, baseline = response()
    changes = []
    for fraction in (1e-4, 1e-2, 1.0):
        _, _, y = response((make_effect(name, fraction * cls.typical),))
        changes.append(np.sqrt(np.mean((y - baseline) ** 2) / np.mean(baseline**2)))
    # Continuity: the change shrinks with the strength, about in proportion.
    assert changes[0] < changes[1] < changes[2]
    assert changes[0] < 3e-3 * changes[2]
    # A typical strength changes the response by a few percent to tens of percent.
    assert 0.01 < changes[2] < 0.6


def _two_amplitudes(effect, forces=(40.0, 120.0), duration=1.5):
    """Identified features and overshoot ratios of two step amplitudes, run as one batch."""
    trunk = HumanTrunk(SUBJECTS["P1"], PARAMS, effects=(effect,))
    steps = [step_force(f, duration_s=duration) for f in forces]
    t = steps[0][0]
    y = trunk.simulate(np.stack([s[1] for s in steps])).t8_displacement_m
    features = [identify_response(t, y[i], steps[i][1]) for i in range(len(forces))]
    # Overshoot above the linear static level: a smaller ratio means more damping on the
    # way up, where the speed is highest.
    static = [f / trunk.static_t8_stiffness_N_per_m for f in forces]
    overshoot = [features[i].d0_m / static[i] - 1.0 for i in range(len(forces))]
    return features, overshoot


def test_softening_lowers_the_frequency_as_amplitude_grows():
    (low, high), _ = _two_amplitudes(make_effect("stiffness_softening", 0.2))
    assert high.wd_Hz < 0.97 * low.wd_Hz
    assert high.d0_m / 120.0 > low.d0_m / 40.0  # compliance per newton grows


def test_quadratic_damping_rises_and_coulomb_falls_with_amplitude():
    _, (low, high) = _two_amplitudes(make_effect("quadratic_damping", 300.0))
    assert high < low - 0.02  # more damping at the larger amplitude
    (f_low, f_high), (c_low, c_high) = _two_amplitudes(make_effect("coulomb_friction", 3.0))
    assert c_high > c_low + 0.02  # friction matters less at the larger amplitude
    assert f_high.damping_ratio < f_low.damping_ratio - 0.01


def test_coulomb_friction_on_an_sdof_loses_2Fc_over_k_per_half_cycle():
    # Closed form for dry friction on an undamped oscillator: each half cycle the swing
    # about the static level shrinks by 2·F_c/k, a straight-line envelope (viscous damping
    # would shrink it by a constant ratio instead).
    from trunklab.datagen.effects.human import HumanEffectContext

    omega = 2 * np.pi * 3.0
    stiffness = omega**2  # unit modal mass, T8 participation 1
    friction = make_effect("coulomb_friction", 0.05)
    context = HumanEffectContext(stiffness)
    dt = 1.0 / 10000.0
    force = np.ones((1, int(1.1 / dt)))
    q, _ = modal_newmark_t8_nonlinear([omega], [0.0], [1.0], force, dt,
                                      lambda u, v: friction.t8_force(u, v, context))
    swing = q[0, 0] - 1.0 / stiffness
    turning = np.flatnonzero(np.diff(np.sign(np.diff(q[0, 0])))) + 1
    # The first swings, while the peak speed is far above the 5 mm/s regularisation speed.
    amplitudes = np.abs(swing[turning])[:6]
    decrement = -np.diff(amplitudes)
    expected = 2 * friction.strength / stiffness
    assert np.allclose(decrement, expected, rtol=0.03)


def test_batched_nonlinear_trials_equal_single_trials():
    effect = make_effect("quadratic_damping", 200.0)
    trunk = HumanTrunk(SUBJECTS["P2"], PARAMS, effects=(effect,))
    _, a = step_force(90.0, duration_s=0.6)
    _, b = step_force(120.0, duration_s=0.6)
    batch = trunk.simulate(np.stack([a, b])).t8_displacement_m
    # Equal to the Newton tolerance: a batch iterates until all its trials have converged.
    assert np.allclose(batch[1], trunk.simulate(b).t8_displacement_m, rtol=0, atol=1e-12)


def test_steep_friction_at_a_coarse_step_solves_each_step_exactly():
    # 1 kHz and 8 N of dry friction make the per-step equation steep; the Newton solve must
    # still land on its root: under a rising push from rest, T8 never moves backwards.
    friction = make_effect("coulomb_friction", 8.0)
    trunk = HumanTrunk(SUBJECTS["P1"], PARAMS, effects=(friction,))
    t, force = step_force(60.0, duration_s=0.3, fs_hz=1000.0, rise_time_s=0.05)
    y = trunk.simulate(force, dt_s=t[1] - t[0]).t8_displacement_m
    rising = t <= 0.05
    assert np.all(y[rising] >= 0.0)
    assert np.all(np.diff(y[rising]) >= -1e-12)
