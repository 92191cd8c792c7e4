"""The parameter-batched Newmark of the diagnosis is the human model's own dynamics."""

from __future__ import annotations

import numpy as np
from trunklab.datagen.diagnosis.human_batch import simulate_groups
from trunklab.datagen.effects import effect_names, make_effect
from trunklab.datagen.human import SUBJECTS, HumanTrunk, TrunkParameters, step_force


def test_batched_groups_match_human_trunk_simulate():
    anthropometry = SUBJECTS["P1"]
    t, force = step_force(100.0, duration_s=0.8, fs_hz=1000.0)
    forces = np.stack([0.6 * force, 1.4 * force])
    X = np.array([[1.8, 0.35, 0.24], [2.2, 0.30, 0.30]] + [[1.8, 0.35, 0.24]] * 3)
    names = effect_names("human")
    classes = [None, None] + [type(make_effect(n, 0.0)) for n in names]
    strengths = [0.0, 0.0] + [make_effect(n, 0.0).typical * 2 for n in names]
    batched = simulate_groups(anthropometry, X, classes, strengths, forces, t[1] - t[0])
    for g in range(len(X)):
        effects = () if classes[g] is None else (classes[g](strengths[g]),)
        reference = HumanTrunk(anthropometry, TrunkParameters(*X[g]), effects=effects).simulate(
            forces, t[1] - t[0]).t8_displacement_m
        # Ritz modes agree with the exact ones to ~1e-6 (the model's reduced basis).
        np.testing.assert_allclose(batched[g], reference, atol=1e-5 * np.abs(reference).max())
    # The effects change the response (the comparison above is not between zeros).
    assert np.abs(batched[2] - batched[0]).max() > 1e-3 * np.abs(batched[0]).max()


def test_non_broadcasting_effect_falls_back_to_rows():
    # Giving one effect instance an array of strengths is an optimisation; an effect written
    # for scalars only must give the same response through the per-row path.
    from dataclasses import dataclass
    from typing import ClassVar

    from trunklab.datagen.effects.human import CoulombFriction

    @dataclass(frozen=True)
    class ScalarOnlyFriction(CoulombFriction):
        name: ClassVar[str] = ""  # unnamed: not registered

        def t8_force(self, displacement_m, velocity_m_per_s, context):
            strength = float(self.strength)  # TypeError for an array of strengths
            return CoulombFriction(strength).t8_force(displacement_m, velocity_m_per_s, context)

    anthropometry = SUBJECTS["P1"]
    t, force = step_force(100.0, duration_s=0.4, fs_hz=1000.0)
    X = np.array([[1.8, 0.35, 0.24]] * 2)
    fast = simulate_groups(anthropometry, X, [CoulombFriction] * 2, [2.0, 4.0], force[None, :], 1e-3)
    slow = simulate_groups(anthropometry, X, [ScalarOnlyFriction] * 2, [2.0, 4.0], force[None, :], 1e-3)
    np.testing.assert_allclose(slow, fast, rtol=0, atol=1e-12)
