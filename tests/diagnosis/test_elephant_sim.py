"""Batched rod-model runs of the elephant diagnosis: a row's result must not depend on
what else is in its batch (other effects, strengths, durations), and finite differences
in the fits rely on that."""

from __future__ import annotations

import numpy as np

from datagen.diagnosis.elephant_loop import START, trunk_with
from datagen.diagnosis.elephant_sim import simulate_centres


def test_a_row_is_the_same_alone_and_in_a_mixed_batch():
    trunks = [trunk_with(None, 0.0), trunk_with("stiffness_gradient", 0.4),
              trunk_with("tissue_viscosity", 0.003), trunk_with("hydrostatic_pressure", 0.5)]
    numbers = np.tile(START["BE"].as_array(), (len(trunks), 1))
    numbers[:, 2] = [120.0, 150.0, 180.0, 200.0]
    durations = np.array([0.3, 0.4, 0.3, 0.2])
    mixed = simulate_centres(trunks, numbers, durations)
    for k, trunk in enumerate(trunks):
        alone = simulate_centres([trunk], numbers[k:k + 1], durations[k:k + 1])[0]
        np.testing.assert_allclose(mixed[k][: alone.shape[0]], alone, rtol=0, atol=1e-12)
    # The effects do change the motion (the check above is not vacuous).
    baseline = simulate_centres([trunks[0]], numbers[1:2], durations[1:2])[0]
    assert np.abs(mixed[1][: baseline.shape[0]] - baseline).max() > 1e-4
