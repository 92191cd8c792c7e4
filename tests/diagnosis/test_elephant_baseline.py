"""The elephant baseline (paper's or calibrated), its file, and the misfit-robust interval."""

from __future__ import annotations

import json

import numpy as np
import pytest

from trunklab.datagen.diagnosis.elephant_baseline import (ElephantBaseline, LogLinearModulus, baseline_json,
                                                          load_baseline)
from trunklab.datagen.diagnosis.elephant_fit import misfit_robust_sd, strength_information
from trunklab.datagen.errors import InputError


def test_the_default_baseline_is_the_papers_trunk_bit_for_bit():
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    ours, paper = ElephantBaseline().trunk(), ElephantTrunk()
    assert np.array_equal(ours.rod_stiffness_N_m, paper.rod_stiffness_N_m)
    assert ours.baseline_drag_per_s == paper.baseline_drag_per_s and ours.total_mass_kg == paper.total_mass_kg


def test_calibrated_profile_is_log_linear_between_its_knots():
    e = LogLinearModulus((8e5, 1e6, 1.25e6), 2.0)
    assert e(np.array([0.0, 1.0, 2.0])) == pytest.approx([8e5, 1e6, 1.25e6])
    assert e(np.array([0.5]))[0] == pytest.approx(np.sqrt(8e5 * 1e6))  # geometric mean half way
    trunk = ElephantBaseline((8e5, 1e6, 1.25e6), 3.0, 1.0, "ref.csv").trunk()
    assert trunk.baseline_drag_per_s == 3.0
    frac = trunk.topology.rod_arc_m / trunk.length_m
    assert np.all(np.diff(trunk.rod_youngs_modulus_Pa[np.argsort(frac)]) >= -1e-6)


def test_baseline_file_round_trips_and_bad_files_are_input_errors(tmp_path):
    b = ElephantBaseline((9e5, 1e6, 1.1e6), 1.5, 1.0, "ref.csv")
    path = tmp_path / "cal.json"
    path.write_text(json.dumps(baseline_json(b, fit={})))
    assert load_baseline(path) == b
    for text in ("not json", json.dumps({"kind": "something else"}),
                 json.dumps({"kind": "trunklab.elephant_baseline", "baseline": {"drag_per_s": 1}}),
                 json.dumps(baseline_json(ElephantBaseline((9e5, -1.0, 1e6), 1.0, 1.0, "x")))):
        path.write_text(text)
        with pytest.raises(InputError):
            load_baseline(path)
    with pytest.raises(InputError):
        load_baseline(tmp_path / "missing.json")


def test_mass_scale_is_not_identifiable_from_backbones_when_forces_are_free():
    """The calibration's reason for keeping the mass scale at 1: mass a m with E and forces F
    moves as mass m with E / a and forces F / a (same positions)."""
    from trunklab.datagen.elephant.dynamics import simulate_batch
    from trunklab.datagen.elephant.synthetic import reaching_programme
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    heavy = ElephantBaseline(mass_scale=2.0).trunk()
    light = ElephantTrunk(youngs_modulus_Pa=0.5e6)
    programme = reaching_programme(np.random.default_rng(0), light, "BE", 0.15)[None]
    a = simulate_batch(heavy, programme, 0.15, dt_s=2.5e-4).positions_m
    b = simulate_batch(light, programme / 2.0, 0.15, dt_s=2.5e-4).positions_m
    assert np.max(np.abs(a - b)) < 1e-6  # tensions are clipped at 0 alike: F >= 0 iff F / 2 >= 0
    moved = np.max(np.abs(b - b[:, :1]))
    assert moved > 0.01  # the reach moved: the check is not of a trunk at rest


def _cluster_problem(rng, misfit_per_cluster):
    """Clusters of 50 values, one nuisance column each, and a strength column; residuals
    are noise plus a per-cluster systematic offset along the strength's own column."""
    jac, cols, res = [], [], []
    for k in range(8):
        J = rng.normal(size=(50, 1))
        j = rng.normal(size=50) + 0.5
        jac.append(J)
        cols.append(j)
        res.append(rng.normal(0.0, 1.0, 50) + misfit_per_cluster * rng.normal() * j)
    return jac, cols, res


def test_misfit_robust_interval_matches_the_model_one_when_the_model_is_right():
    rng = np.random.default_rng(3)
    ratios = []
    for _ in range(40):
        jac, cols, res = _cluster_problem(rng, 0.0)
        perps, _ = strength_information(jac, cols)
        sd, parts = misfit_robust_sd(perps, res, 1.0, 8)
        ratios.append(sd / parts["model"])
        assert parts["chi2_per_dof"] == pytest.approx(1.0, abs=0.2)
    assert 1.0 <= np.median(ratios) < 1.4  # the sandwich's sampling error only


def test_misfit_robust_interval_widens_with_a_misfit_correlated_within_reaches():
    """A systematic error per reach (what a model that is not the trunk leaves) makes the
    model-based sd far too small; the sandwich over reaches sees the scatter of the
    reaches' own strength estimates."""
    rng = np.random.default_rng(4)
    estimates, sds, models = [], [], []
    for _ in range(100):
        jac, cols, res = _cluster_problem(rng, 0.3)
        perps, info = strength_information(jac, cols)
        estimates.append(sum(p @ r for p, r in zip(perps, res)) / info)
        sd, parts = misfit_robust_sd(perps, res, 1.0, 8)
        sds.append(sd)
        models.append(parts["model"])
    spread = np.std(estimates)  # the true sd of the strength estimate
    assert np.median(models) < 0.5 * spread  # the model-based interval is too narrow
    assert 0.7 * spread < np.median(sds) < 1.5 * spread  # the robust one is about right
