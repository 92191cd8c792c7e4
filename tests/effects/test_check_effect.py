"""``check_effect`` runs an effect through its family's dynamics and fails a broken one.

Each broken effect below breaks exactly one clause of the contract; the check must name
that clause and pass the others, and the shipped effects must pass all four.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from trunklab.effects import ElephantEffect, HumanEffect
from trunklab.effects.testing import EffectContractError, check_effect


@dataclass(frozen=True)
class OffsetAtZero(HumanEffect, register=False):
    """Adds a 2 N preload even at strength 0: strength 0 is not the baseline."""

    name: ClassVar[str] = "broken_offset_at_zero"
    typical: ClassVar[float] = 100.0

    def force(self, strength, u, v, context):
        return strength * v * np.abs(v) + 2.0


@dataclass(frozen=True)
class SwitchedOn(HumanEffect, register=False):
    """A 30 % softening that any non-zero strength switches fully on: not continuous."""

    name: ClassVar[str] = "broken_switched_on"
    typical: ClassVar[float] = 0.1

    def force(self, strength, u, v, context):
        return -0.3 * np.sign(strength) * context.static_t8_stiffness_N_per_m * u


@dataclass(frozen=True)
class Invisible(HumanEffect, register=False):
    """A damping far below what a laser at T8 could ever see at its typical strength."""

    name: ClassVar[str] = "broken_invisible"
    typical: ClassVar[float] = 1e-9

    def force(self, strength, u, v, context):
        return strength * v


@dataclass(frozen=True)
class CoupledRows(HumanEffect, register=False):
    """Damps every row by the batch's mean velocity: one row depends on the others."""

    name: ClassVar[str] = "broken_coupled_rows"
    typical: ClassVar[float] = 200.0

    def force(self, strength, u, v, context):
        return strength * np.mean(v) * np.ones_like(v)


@dataclass(frozen=True)
class SofterAtZero(ElephantEffect, register=False):
    """Softens every rod by 10 % whatever the strength (so it is not continuous at 0 either)."""

    name: ClassVar[str] = "broken_softer_at_zero"
    typical: ClassVar[float] = 0.2

    def modulus_factor(self, arc_fraction, rod_family, rod_kind):
        return np.full(np.shape(arc_fraction), 0.9) - self.strength * np.asarray(arc_fraction)


@pytest.mark.parametrize("cls, broken", [
    (OffsetAtZero, {"baseline_at_zero", "continuous"}),  # a preload is also a jump at 0
    (SwitchedOn, {"continuous"}),
    (Invisible, {"visible_at_typical"}),
    (CoupledRows, {"rows_independent"}),
])
def test_each_broken_human_effect_fails_its_clause(cls, broken):
    result = check_effect(cls, raise_on_failure=False)
    assert {o.name for o in result.outcomes if not o.passed} == broken
    with pytest.raises(EffectContractError, match=sorted(broken)[0]):
        result.raise_if_failed()


def test_a_broken_elephant_effect_fails_at_zero():
    result = check_effect(SofterAtZero, raise_on_failure=False)
    assert not result.passed
    failed = {o.name for o in result.outcomes if not o.passed}
    assert failed == {"baseline_at_zero", "continuous"}


# One per family (the shipped effects' continuity and visibility are also tested with their
# families: tests/human/test_human_effects.py, tests/elephant/test_elephant_effects.py).
@pytest.mark.parametrize("name", ["coulomb_friction", "tissue_viscosity"])
def test_shipped_effects_keep_the_contract(name):
    result = check_effect(name)
    assert result.passed, result.failures()
    assert result.to_json()["checks"][0]["name"] == "baseline_at_zero"


def test_finite_difference_derivatives_match_the_closed_form():
    """The default derivatives of a plug-in that writes only ``force`` agree with the
    closed forms the shipped effects give (the Newton step of the dynamics uses them)."""
    from trunklab.datagen.effects.human import HumanEffect as Base
    from trunklab.datagen.effects.human import HumanEffectContext, StiffnessSoftening

    context = HumanEffectContext(static_t8_stiffness_N_per_m=4000.0)
    u = np.linspace(-0.03, 0.03, 13)
    v = np.linspace(-0.3, 0.3, 13)
    effect = StiffnessSoftening(0.4)
    closed = effect.force_with_derivatives(0.4, u, v, context)
    numeric = Base.force_with_derivatives(effect, 0.4, u, v, context)
    for a, b in zip(closed, numeric):
        np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-6)
