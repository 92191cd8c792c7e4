"""Newmark average acceleration on an SDOF system against the closed-form step response."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.human.newmark import modal_newmark_filter, modal_newmark_loop

# Chopra's classic SDOF: m = 0.2533 kg, k = 10 N/m, ζ = 0.05 (T_n = 1 s).
MASS, STIFFNESS, ZETA = 0.2533, 10.0, 0.05
OMEGA = np.sqrt(STIFFNESS / MASS)


def closed_form_step(t, force=1.0):
    wd = OMEGA * np.sqrt(1 - ZETA**2)
    envelope = np.exp(-ZETA * OMEGA * t)
    return force / STIFFNESS * (1 - envelope * (np.cos(wd * t) + ZETA / np.sqrt(1 - ZETA**2) * np.sin(wd * t)))


def newmark_step(dt, t_end=2.0):
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    load = np.ones_like(t) / MASS  # unit-mass modal load of a 1 N step applied at t = 0
    return t, modal_newmark_loop([OMEGA], [ZETA], load[None, :], dt)[0]


def test_step_response_matches_closed_form():
    t, u = newmark_step(1e-3)
    assert np.max(np.abs(u - closed_form_step(t))) < 1e-3 * np.max(np.abs(closed_form_step(t)))


def test_second_order_convergence_in_dt():
    steps = np.array([0.02, 0.01, 0.005, 0.0025])
    errors = []
    for dt in steps:
        t, u = newmark_step(dt)
        errors.append(np.max(np.abs(u - closed_form_step(t))))
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.15)


def test_no_numerical_damping_without_physical_damping():
    dt, n = 0.01, 5000
    load = np.zeros(n)
    load[:2] = [0.0, 1.0]  # a short kick, then free vibration
    u = modal_newmark_loop([OMEGA], [0.0], load[None, :], dt)[0]
    v = np.gradient(u, dt)
    energy = 0.5 * (v**2 + OMEGA**2 * u**2)
    early, late = energy[100:600].max(), energy[-500:].max()
    assert late == pytest.approx(early, rel=0.02)


def test_filter_form_equals_the_loop_to_round_off():
    rng = np.random.default_rng(0)
    omega = np.array([3.0, 17.0, 80.0, 400.0])
    zeta = np.array([0.0, 0.05, 0.3, 0.9])
    load = rng.normal(size=(3, 1500)).cumsum(axis=1)
    loop = modal_newmark_loop(omega, zeta, np.broadcast_to(load[:, None, :], (3, 4, 1500)), 1e-3)
    fast = modal_newmark_filter(omega, zeta, load, 1e-3)
    assert np.max(np.abs(fast - loop)) <= 1e-9 * np.max(np.abs(loop))


def test_fft_convolution_equals_the_filter_even_with_an_initial_force():
    from trunklab.datagen.human.convolution import convolve_modes, modal_kernels

    rng = np.random.default_rng(2)
    omega = np.array([12.0, 40.0, 150.0])
    zeta = np.array([0.2, 0.1, 0.5])
    load = 5.0 + rng.normal(size=(2, 900)).cumsum(axis=1)  # F[0] != 0 on purpose
    kernels = modal_kernels(omega, zeta, 5e-4, 900)
    reference = modal_newmark_filter(omega, zeta, load, 5e-4)
    assert np.max(np.abs(convolve_modes(kernels, load) - reference)) <= 1e-9 * np.max(np.abs(reference))
    weights = np.array([0.3, -1.0, 2.0])
    weighted = np.einsum("n,bnt->bt", weights, reference)
    assert np.max(np.abs(convolve_modes(kernels, load, weights) - weighted)) <= 1e-9 * np.max(np.abs(weighted))
