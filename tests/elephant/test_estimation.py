"""Force estimation: clean-data recovery of the per-segment forces within 2 %, error growing
with noise, a DPP problem, and failed steps flagged."""

import numpy as np
import pytest

from trunklab.datagen.elephant import ElephantTrunk, generate_reaching_trials
from trunklab.datagen.elephant.estimation import StepProblem, estimate_forces


@pytest.fixture(scope="module")
def trial():
    trunk = ElephantTrunk()
    _, truth = generate_reaching_trials(2, seed=11, trunk=trunk, duration_range_s=(1.0, 1.2))
    return trunk, truth


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_problem_is_dpp(trial):
    assert StepProblem(trial[0]).problem.is_dcp(dpp=True)


def test_clean_recovery_within_two_percent(trial):
    trunk, truth = trial
    for k in range(2):
        est = estimate_forces(trunk, truth.t_s[k], truth.positions_m[k])
        assert not est.failed.any()
        true = truth.segment_forces_N[k]
        for v in range(3):  # dF_L, F_mL, F_R separately
            assert _rel(est.segment_forces_N[..., v], true[..., v]) < 0.02
        assert np.median(est.residual_rel) < 1e-2


def test_error_grows_with_noise(trial):
    trunk, truth = trial
    rng = np.random.default_rng(0)
    errors = []
    for noise in (0.0, 2e-4, 1e-3):
        pos = truth.positions_m[1] + rng.normal(0, noise, truth.positions_m[1].shape)
        est = estimate_forces(trunk, truth.t_s[1], pos)
        errors.append(_rel(est.segment_forces_N, truth.segment_forces_N[1]))
    assert errors[0] < errors[1] < errors[2]


def test_infeasible_step_is_flagged(trial):
    trunk, truth = trial
    pos = truth.positions_m[0][:15].copy()
    # Pushing the tip sections apart needs compressive muscles: residual must show it.
    pos[:, -10:, 2] -= np.linspace(0, 0.5, 15)[:, None]
    est = estimate_forces(trunk, truth.t_s[0][:15], pos)
    assert est.residual_rel.max() > 0.05 or est.failed.any()
    assert len(est.status) == 15
