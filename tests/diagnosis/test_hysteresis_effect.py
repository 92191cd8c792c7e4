"""Dahl's presliding friction, a library effect with a state: compiled equals Python, and the
loop is Dahl's.

The compiled recursion's DAHL term is held to the effect's own stateful Python path (the
class without its ``kernel_term``); the effect's state along a prescribed motion is held to
the closed-form branches of Dahl's loop and to discovery's independent ``dahl_state``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.datagen.diagnosis.discovery_terms import dahl_state
from trunklab.datagen.diagnosis.human_batch import simulate_groups, simulate_rows
from trunklab.datagen.effects.base import diagnosis_candidates
from trunklab.datagen.effects.human import CoulombFriction, DahlFriction, HumanEffectContext, StiffnessSoftening
from trunklab.datagen.human import SUBJECTS, step_force


@dataclass(frozen=True)
class _PythonDahl(DahlFriction, register=False):
    name: ClassVar[str] = ""


def test_compiled_dahl_equals_the_stateful_python_path():
    assert _PythonDahl.kernel_terms(1.0) is None and DahlFriction.kernel_terms(1.0) is not None
    t, force = step_force(120.0, duration_s=0.6, fs_hz=1000.0)
    X = np.array([[1.8, 0.35, 0.24], [2.3, 0.3, 0.3]])
    compiled = simulate_groups(SUBJECTS["P2"], X, [DahlFriction] * 2, [4.0, 8.0], force[None], 1e-3)
    python = simulate_groups(SUBJECTS["P2"], X, [_PythonDahl] * 2, [4.0, 8.0], force[None], 1e-3)
    linear = simulate_groups(SUBJECTS["P2"], X, [None] * 2, [0.0] * 2, force[None], 1e-3)
    np.testing.assert_allclose(compiled, python, rtol=0, atol=1e-11)
    assert np.abs(compiled - linear).max() > 1e-2 * np.abs(linear).max()


def test_compiled_dahl_beside_other_terms_equals_python():
    from trunklab.datagen.diagnosis.human_batch import modal_rows

    row = modal_rows(SUBJECTS["P2"], np.array([1.8, 0.35, 0.24]))
    t, force = step_force(120.0, duration_s=0.6, fs_hz=1000.0)
    terms = [((StiffnessSoftening, 0.2), (DahlFriction, 6.0)), ((DahlFriction, 3.0), (CoulombFriction, 2.0))]
    plain = [((StiffnessSoftening, 0.2), (_PythonDahl, 6.0)), ((_PythonDahl, 3.0), (CoulombFriction, 2.0))]
    np.testing.assert_allclose(simulate_rows([row, row], terms, force[None], 1e-3),
                               simulate_rows([row, row], plain, force[None], 1e-3), rtol=0, atol=1e-11)


def _force_along(effect, u, dt):
    context = HumanEffectContext(7000.0, dt)
    state = effect.initial_state(effect.strength, (1,), context)
    out = []
    for x in u:
        out.append(effect.force_with_derivatives(effect.strength, np.array([x]), np.zeros(1), context, state)[0][0])
        state = effect.advance(effect.strength, np.array([x]), np.zeros(1), context, state)
    return np.array(out)


def test_the_state_follows_dahls_loop():
    z_c = DahlFriction.presliding_displacement_m
    effect = DahlFriction(10.0)
    u_max = 3 * z_c
    up = np.linspace(0.0, u_max, 13)[1:]
    down = np.linspace(u_max, -u_max, 25)[1:]
    force = _force_along(effect, np.concatenate([up, down]), 1e-3)
    # Closed form: up from rest F (1 - exp(-u / z_c)); back down from the top
    # F (-1 + (w_top + 1) exp(-(u_max - u) / z_c)).
    w_top = 1 - np.exp(-u_max / z_c)
    np.testing.assert_allclose(force[: up.size], 10.0 * (1 - np.exp(-up / z_c)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(force[up.size:], 10.0 * (-1 + (w_top + 1) * np.exp(-(u_max - down) / z_c)),
                               rtol=0, atol=1e-12)
    # The same along an irregular motion as discovery's independent state (z, in metres).
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.normal(0.0, 0.4 * z_c, 300))
    np.testing.assert_allclose(_force_along(effect, u, 1e-3), 10.0 * dahl_state(u, z_c) / z_c, rtol=0, atol=1e-9)


def test_the_derivative_is_the_forces_slope_at_a_fixed_state():
    effect = DahlFriction(10.0)
    context = HumanEffectContext(7000.0, 1e-3)
    state = np.array([[0.4, 0.001], [-0.7, 0.002], [0.9, -0.003]])
    u = state[:, 1] + np.array([2e-4, -3e-4, 1e-4])  # steps away from each reversal point
    f, d_du, d_dv = effect.force_with_derivatives(10.0, u, np.zeros(3), context, state)
    h = 1e-9
    numeric = (effect.force(10.0, u + h, 0, context, state) - effect.force(10.0, u - h, 0, context, state)) / (2 * h)
    np.testing.assert_allclose(d_du, numeric, rtol=1e-6)
    assert np.all(d_dv == 0)


def test_dahl_friction_is_a_diagnosis_candidate():
    assert "dahl_friction" in diagnosis_candidates("human")
