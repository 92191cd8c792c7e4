"""The compiled modal Newmark equals the Python recursion, effect by effect.

The Python path (:func:`trunklab.datagen.human.nonlinear.modal_newmark_t8_nonlinear`) is the
reference the human model itself runs and that tests/human holds to closed forms; a copy of
each library effect that does not name a compiled term takes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from trunklab.datagen.diagnosis.human_batch import simulate_groups, simulate_rows
from trunklab.datagen.diagnosis.linear_approximation import ModalApproximation
from trunklab.datagen.effects.human import (CoulombFriction, QuadraticDamping, StiffnessSoftening,
                                            StrainStiffening)
from trunklab.datagen.human import SUBJECTS, step_force

LIBRARY = [StiffnessSoftening, StrainStiffening, QuadraticDamping, CoulombFriction]


def _python_copy(cls):
    @dataclass(frozen=True)
    class Plain(cls, register=False):
        name: ClassVar[str] = ""

    assert Plain.kernel_terms(1.0) is None and cls.kernel_terms(1.0) is not None
    return Plain


@pytest.mark.parametrize("cls", LIBRARY, ids=lambda c: c.name)
def test_compiled_equals_python_on_the_fe_modes(cls):
    t, force = step_force(120.0, duration_s=0.6, fs_hz=1000.0)
    X = np.array([[1.8, 0.35, 0.24], [2.3, 0.3, 0.3]])
    strengths = [2 * cls.typical, 4 * cls.typical]
    compiled = simulate_groups(SUBJECTS["P2"], X, [cls] * 2, strengths, force[None], 1e-3)
    python = simulate_groups(SUBJECTS["P2"], X, [_python_copy(cls)] * 2, strengths, force[None], 1e-3)
    np.testing.assert_allclose(compiled, python, rtol=0, atol=1e-11)
    linear = simulate_groups(SUBJECTS["P2"], X, [None] * 2, [0.0] * 2, force[None], 1e-3)
    assert np.abs(compiled - linear).max() > 1e-3 * np.abs(linear).max()


def test_compiled_equals_python_with_rates_residues_and_several_effects():
    structure = ModalApproximation(2, 1.5e-4, 1e-3)
    x = np.array([1.0, 3.4, 0.3, 0.1, -0.1, 12.0, 0.35, -0.05, 0.05])
    row = structure.rows(x)
    t, force = step_force(120.0, duration_s=0.6, fs_hz=1000.0)
    terms = [((StiffnessSoftening, 0.2), (CoulombFriction, 5.0), (QuadraticDamping, 300.0)),
             ((StiffnessSoftening, 0.2), (CoulombFriction, 5.0), (QuadraticDamping, 0.0))]
    plain = [tuple((_python_copy(c), s) for c, s in row) for row in terms]
    compiled = simulate_rows([row, row], terms, force[None], 1e-3)
    python = simulate_rows([row, row], plain, force[None], 1e-3)
    np.testing.assert_allclose(compiled, python, rtol=0, atol=1e-11)
    assert np.abs(compiled[0] - compiled[1]).max() > 1e-3 * np.abs(compiled).max()
