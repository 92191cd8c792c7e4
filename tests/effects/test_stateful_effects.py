"""Effects with a state: carried by the Newmark step, checked by ``check_effect``.

The stateful example plug-in (a Maxwell branch written with ``force`` and ``advance`` only)
runs through the Python Newmark with its state; the compiled recursion's own Maxwell term
(the linear stage's ``viscoelastic_relaxation`` element, a different code path written
before the state contract) must give the same response. Broken stateful effects fail the
clause they break.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from trunklab.datagen.diagnosis.human_batch import modal_rows, simulate_rows
from trunklab.datagen.diagnosis.linear_elements import ElementForce
from trunklab.datagen.errors import InputError
from trunklab.datagen.human import SUBJECTS, nonlinear_kernel, step_force
from trunklab.effects import HumanEffect, HumanEffectContext, load_plugins, make_effect
from trunklab.effects.testing import check_effect

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "plugins" / "human_maxwell_branch.py"
X = np.array([1.8, 0.35, 0.24])


def _maxwell_class():
    load_plugins([str(EXAMPLE)])
    return type(make_effect("maxwell_branch", 0.0))


def test_stateful_plugin_equals_the_compiled_maxwell_term():
    cls = _maxwell_class()
    t, force = step_force(120.0, duration_s=0.8, fs_hz=1000.0)
    row = modal_rows(SUBJECTS["P2"], X)
    strengths = [0.3, 0.6]
    plug = simulate_rows([row, row], [((cls, s),) for s in strengths], force[None], 1e-3)
    compiled = simulate_rows([row, row], [((ElementForce(nonlinear_kernel.RELAXATION, cls.time_constant_s), s),)
                                          for s in strengths], force[None], 1e-3)
    linear = simulate_rows([row], [()], force[None], 1e-3)
    peak = np.abs(linear).max()
    np.testing.assert_allclose(plug, compiled, rtol=0, atol=1e-9 * peak)
    assert np.abs(plug[1] - linear[0]).max() > 0.05 * peak  # the branch stiffens it visibly
    # Rows with other terms beside it keep their own state: a row of the batch alone is the same.
    alone = simulate_rows([row], [((cls, 0.6),)], force[None], 1e-3)
    np.testing.assert_allclose(plug[1], alone[0], rtol=0, atol=1e-15)


def test_stateful_plugin_keeps_the_contract():
    result = check_effect(_maxwell_class())
    names = [o.name for o in result.outcomes]
    assert names[-2:] == ["state_contract", "repeatable"] and result.passed


def test_a_memoryless_effect_is_checked_as_before():
    names = [o.name for o in check_effect("coulomb_friction").outcomes]
    assert names == ["baseline_at_zero", "continuous", "visible_at_typical", "rows_independent"]


@dataclass(frozen=True)
class _Drag(HumanEffect, register=False):
    """A first-order lag of the velocity (a valid stateful effect the broken ones change)."""

    name: ClassVar[str] = "lagged_drag"
    typical: ClassVar[float] = 300.0
    tau: ClassVar[float] = 0.05

    def initial_state(self, strength, shape, context):
        return np.zeros(tuple(shape) + (1,))

    def force(self, strength, u, v, context, state):
        a = context.dt_s / self.tau
        return strength * (state[..., 0] + a * v) / (1.0 + a)

    def advance(self, strength, u, v, context, state):
        a = context.dt_s / self.tau
        return ((state[..., 0] + a * v) / (1.0 + a))[..., None] * np.ones_like(state)


@dataclass(frozen=True)
class _WritesItsState(_Drag, register=False):
    """Counts its own calls in a second state column, written inside ``force``: the Newton
    iteration's evaluations change the state it was handed."""

    name: ClassVar[str] = "broken_writes_its_state"

    def initial_state(self, strength, shape, context):
        return np.zeros(tuple(shape) + (2,))

    def force(self, strength, u, v, context, state):
        state[..., 1] += 1.0
        return super().force(strength, u, v, context, state)

    def advance(self, strength, u, v, context, state):
        lag = super().advance(strength, u, v, context, state[..., :1])[..., 0]
        return np.stack([lag, state[..., 1]], axis=-1)


_HIDDEN: dict = {}


@dataclass(frozen=True)
class _StateOnTheClass(_Drag, register=False):
    """Keeps its lag in a module-level store instead of the state array it is handed."""

    name: ClassVar[str] = "broken_state_on_the_class"

    def force(self, strength, u, v, context, state):
        a = context.dt_s / self.tau
        return strength * (_HIDDEN.get("lag", 0.0) + a * v) / (1.0 + a)

    def advance(self, strength, u, v, context, state):
        a = context.dt_s / self.tau
        _HIDDEN["lag"] = np.mean((_HIDDEN.get("lag", 0.0) + a * v) / (1.0 + a))
        return state


def test_a_valid_stateful_effect_passes():
    assert check_effect(_Drag).passed


@pytest.mark.parametrize("cls, broken", [
    (_WritesItsState, "state_contract"),
    (_StateOnTheClass, "repeatable"),
])
def test_each_broken_stateful_effect_fails_its_clause(cls, broken):
    result = check_effect(cls, raise_on_failure=False)
    assert broken in {o.name for o in result.outcomes if not o.passed}


def test_the_memoryless_model_path_refuses_a_state():
    with pytest.raises(InputError, match="internal state"):
        make_effect("dahl_friction", 2.0).t8_force(np.zeros(1), np.zeros(1), HumanEffectContext(7000.0))


def test_the_models_own_simulate_carries_a_plugins_state():
    """HumanTrunk.simulate reaches effects only through their memoryless hook; the Newmark
    run's scope gives a stateful plug-in its state there, a row per force record."""
    from trunklab.datagen.diagnosis.human_batch import simulate_groups
    from trunklab.datagen.human import HumanTrunk, TrunkParameters

    cls = _maxwell_class()
    t, force = step_force(100.0, duration_s=0.6, fs_hz=1000.0)
    forces = np.stack([0.6 * force, 1.4 * force])
    model = HumanTrunk(SUBJECTS["P1"], TrunkParameters(*X), effects=(cls(0.4),)).simulate(forces, 1e-3)
    batched = simulate_groups(SUBJECTS["P1"], X[None], [cls], [0.4], forces, 1e-3)[0]
    # Ritz modes agree with the exact ones to ~1e-6 (as tests/diagnosis/test_human_batch.py).
    np.testing.assert_allclose(model.t8_displacement_m, batched, atol=1e-5 * np.abs(batched).max())
    plain = HumanTrunk(SUBJECTS["P1"], TrunkParameters(*X)).simulate(forces, 1e-3).t8_displacement_m
    assert np.abs(batched - plain).max() > 0.02 * np.abs(plain).max()
