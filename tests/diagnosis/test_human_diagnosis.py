"""Human diagnosis on synthetic data with a hidden effect: the right effect, or none.

Each human effect is planted weak at three times the realistic noise (0.15 mm laser, 1.5 N
load cell) and strong at the realistic noise. The diagnosis only sees the measurement
file; the tests check only what it reports against what was planted.
"""

from __future__ import annotations

import zlib

import pytest

from trunklab.datagen.diagnosis.loop import run_loop
from trunklab.datagen.diagnosis.run import build_adapter

CASES = [
    (effect, strength, noise)
    for effect, strengths in (
        ("stiffness_softening", (0.15, 0.3)),
        ("quadratic_damping", (300.0, 800.0)),
        ("coulomb_friction", (8.0, 15.0)),
    )
    # The weak plant at three times the noise and the strong one at realistic noise: the two
    # corners of the matrix; the scorecard (python -m trunklab.datagen.diagnosis.scorecard)
    # runs all four cells of every effect.
    for strength, noise in ((strengths[0], "3"), (strengths[1], "1"))
]


def diagnose_file(path):
    # One step: these cases plant one effect each and judge the first step's decision;
    # tests/diagnosis/test_stepwise.py runs the steps after it.
    adapter, _ = build_adapter("human", path)
    return run_loop(adapter, progress=False, max_steps=1)


@pytest.mark.parametrize("effect, strength, noise", CASES)
def test_planted_effect_is_found_and_heldout_error_halves(synth_human, effect, strength, noise):
    seed = zlib.crc32(effect.encode()) % 100  # fixed per effect (str hashes are salted)
    report = diagnose_file(synth_human(f"{effect}={strength}", noise=noise, seed=seed))
    assert report["ranking"][0]["effect"] == effect
    assert report["missing_effect"] == effect
    with_effect = report["with_effect"]
    # The held-out misfit beyond noise at least halved (chi^2 per value minus 1). Not the
    # relative error: the linear stage may fit part of an amplitude effect with a linear
    # approximation (more modes than the FE), leaving a baseline error already near the
    # noise floor.
    base_excess = report["baseline"]["heldout_chi2_per_dof"] - 1.0
    assert with_effect["heldout_chi2_per_dof"] - 1.0 <= 0.5 * base_excess
    assert with_effect["heldout_error"] < report["baseline"]["heldout_error"]
    lo, hi = with_effect["ci95"]
    assert lo > 0
    # The fitted strength is the planted one to within a third (the interval is reported;
    # its coverage is measured by the scorecard, not asserted on one draw).
    assert with_effect["strength"] == pytest.approx(strength, rel=0.35)


@pytest.mark.parametrize("noise, seed", [("1", 11), ("3", 12)])
def test_null_data_reports_no_effect(synth_human, noise, seed):
    report = diagnose_file(synth_human("none", noise=noise, seed=seed))
    assert report["missing_effect"] is None
    assert report["with_effect"] is None
    # With no effect the misfit is noise: the laser's, plus the load cell's noise carried
    # through the model (the measured force is its input), which adds some 10-20 % to the
    # chi^2 of a laser-noise scale; a missing effect gives tens to thousands.
    assert 0.9 < report["baseline"]["chi2_per_dof"] < 1.4
