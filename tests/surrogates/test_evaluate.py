"""Evaluation: held-out metrics, side-by-side timing and the elephant inverse driven by physics."""

from __future__ import annotations

import json

import numpy as np
import pytest

from trunklab.surrogates import evaluate_surrogate, train_surrogate
from trunklab.surrogates.drive import StereotypicalLawsBaseline
from tiny_databases import ElephantFixturePhysics, HumanFixturePhysics


def test_human_forward_eval_writes_the_contract_keys(human_forward_ckpt, human_db, tmp_path):
    result = evaluate_surrogate(human_forward_ckpt, human_db, physics=HumanFixturePhysics(),
                                plot_path=tmp_path / "eval.png", timing_repeats=1)
    for key in ("t8_series_rel_l2", "d0_rel", "wn_rel"):
        assert 0 <= result["heldout"][key] < 1
    assert result["database"]["matches_checkpoint"]
    assert result["speedup_vs_physics"] == pytest.approx(
        result["timing"]["physics_s_per_row"] / result["timing"]["surrogate_s_per_row"])
    # the rerun physics is the computation that made the rows
    assert max(result["timing"]["physics_reproduces_database"].values()) < 1e-5
    assert result["regions"]["weakest"]["input"] in {b for b in result["regions"]["by_input"]}
    assert (tmp_path / "eval.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    json.dumps(result)  # everything returned is JSON


def test_elephant_inverse_is_judged_by_the_forces_it_makes_the_physics_reach(elephant_db, tmp_path):
    train_surrogate(elephant_db, "elephant-inverse", tmp_path / "ei", epochs=80, progress=False)
    physics = ElephantFixturePhysics()
    result = evaluate_surrogate(tmp_path / "ei", elephant_db, physics=physics, timing_repeats=1)
    n_seg = 9
    for key in ("curvature_mae_surrogate", "curvature_mae_linear_laws",
                "curvature_mae_quadratic_laws", "curvature_mae_database_forces"):
        assert len(result[key]) == n_seg
    # the recorded forces reproduce the desired shape: the comparison's floor is zero
    assert max(result["curvature_mae_database_forces"]) < 1e-4
    assert result["n_trials_driven"] > 0
    # the fixture's curvature has a dF_L x F_mL term (tiny_databases.elephant_shape): a
    # second-order law holds it, a linear one cannot
    assert np.mean(result["curvature_mae_quadratic_laws"]) < np.mean(result["curvature_mae_linear_laws"])


def test_the_laws_baseline_recovers_a_shape_made_by_linear_laws():
    """On a trunk that obeys Eqs. 12-14 exactly, the fitted laws invert without error."""
    rng = np.random.default_rng(0)
    n, seg = 200, 9
    delta, mean = rng.uniform(-50, 50, (n, seg)), rng.uniform(0, 40, (n, seg))
    radial = 5.0 + 0.2 * delta - 0.5 * mean  # Eq. 14 holds exactly
    curvature = 1.0 + 0.8 * delta + 0.1 * radial - 0.05 * mean
    length = 0.2 + 1e-4 * radial - 2e-4 * mean + 1e-5 * delta
    train = {"curvature_signed_deg_per_m": curvature, "segment_length_m": length,
             "delta_force_longitudinal_N": delta, "mean_force_longitudinal_N": mean,
             "force_radial_N": radial}
    forces = StereotypicalLawsBaseline().fit(train).forces(train)
    for name in ("delta_force_longitudinal_N", "mean_force_longitudinal_N", "force_radial_N"):
        np.testing.assert_allclose(forces[name], train[name], atol=1e-6)
