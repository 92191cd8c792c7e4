"""Batched rod-model runs of the elephant diagnosis: a row's result must not depend on
what else is in its batch (other effects, strengths, durations), and finite differences
in the fits rely on that."""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.elephant_heldout import START
from trunklab.datagen.diagnosis.elephant_loop import trunk_with
from trunklab.datagen.diagnosis.elephant_sim import simulate_centres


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


def test_numbers_that_leave_the_programme_unchanged_get_zero_columns_without_runs():
    """A bend-class reach's longitudinal target is its floor, so the relaxed stress is
    inactive: its column must be exactly zero and cost no run, while every other column is
    the plain finite difference of two simulations."""
    from trunklab.datagen.diagnosis import elephant_sim
    from trunklab.datagen.diagnosis.elephant_fit import FD_STEP, linearise
    from trunklab.datagen.diagnosis.elephant_sim import MeasuredTrial

    trunk = trunk_with(None, 0.0)
    x = START["B"].as_array()
    t = np.arange(31) / 100.0
    centre = simulate_centres([trunk], x[None], np.array([0.3]))[0]
    trial = MeasuredTrial("T", "B", t, centre)
    before = elephant_sim.RUNS["reaches"]
    _, residual, jac, _ = linearise([trial], [trunk], x[None])
    relaxed = 6
    assert np.all(jac[0][:, relaxed] == 0.0)
    # The point and 8 differences: the relaxed stress and the uniform radial contraction's
    # two shape numbers need none.
    assert np.all(jac[0][:, [9, 10]] == 0.0)
    assert elephant_sim.RUNS["reaches"] - before == 1 + (x.size - 3)
    assert np.allclose(residual[0], 0.0, atol=1e-12)
    for j in (2, 3):  # bend and centre: plain differences of two runs
        p = x.copy()
        p[j] += FD_STEP[j]
        moved = simulate_centres([trunk], p[None], np.array([0.3]))[0]
        np.testing.assert_allclose(jac[0][:, j], ((moved - centre) / FD_STEP[j]).ravel(), rtol=0, atol=1e-9)
        assert np.abs(jac[0][:, j]).max() > 0


def test_held_out_starts_move_by_the_mean_change_of_the_same_class():
    from trunklab.datagen.diagnosis.elephant_heldout import transferred_start
    from trunklab.datagen.diagnosis.elephant_sim import MeasuredTrial

    def trial(cls):
        return MeasuredTrial("T", cls, np.zeros(2), np.zeros((2, 10, 3)))

    trials = [trial("B"), trial("BE"), trial("B"), trial("BE"), trial("none")]
    base = np.arange(5 * 9, dtype=float).reshape(5, 9)
    fit_k, held_k = [0, 1, 2], [3, 4]
    refit = base[fit_k] + np.array([[1.0] * 9, [10.0] * 9, [3.0] * 9])
    out = transferred_start(trials, fit_k, held_k, base, refit)
    np.testing.assert_allclose(out[0], base[3] + 10.0)  # the one BE fitting trial
    np.testing.assert_allclose(out[1], base[4] + 14.0 / 3.0)  # no "none" trial: all of them
