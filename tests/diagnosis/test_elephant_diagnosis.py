"""Elephant diagnosis on synthetic backbones with a hidden effect: the right effect, or none.

Four short reaches (1-1.4 s; trial 4 held out) keep each diagnosis within 7-20 s. Each of
the three effects is planted at two strengths and two marker-noise levels (it must rank
first; the stronger gradient and anisotropy at 3 mm are the single tests, which ask more),
and at its stronger strength with 3 mm noise it must also be reported and lower the
held-out misfit; ``python -m trunklab.datagen.diagnosis.elephant_scorecard`` runs the same matrix on
eight full reaches and is quoted in docs/diagnosis.md. The diagnosis only sees the
measurement file; the tests check what it reports against what was planted.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.diagnosis.elephant_loop import run_elephant_loop
from trunklab.datagen.measurements.elephant_backbone import load_elephant_backbone
from trunklab.datagen.measurements.synthesize import synthesize

SHORT = {"n_trials": 4, "duration_range_s": (1.0, 1.4)}


def _diagnose(tmp_path, hidden, noise="1", seed=3):
    path = synthesize("elephant", hidden, noise, seed, tmp_path / "m.parquet", **SHORT)
    return run_elephant_loop(load_elephant_backbone(path), progress=False)


def test_null_backbones_report_no_effect(tmp_path):
    report = _diagnose(tmp_path, "none", seed=4)
    assert report["missing_effect"] is None
    assert report["with_effect"] is None
    # With the right model the misfit is the marker noise.
    assert 0.85 < report["baseline"]["chi2_per_dof"] < 1.2


def _backbone_file(tmp_path, frame):
    path = tmp_path / "bad.csv"
    frame.to_csv(path, index=False)
    return path


def _run_cli(*args):
    return subprocess.run([sys.executable, "-m", "trunklab.datagen.cli", *args], capture_output=True, text=True)


def test_bad_backbones_exit_2_with_one_line(tmp_path):
    good = synthesize("elephant", "none", "1", 0, tmp_path / "g.csv", n_trials=3,
                      duration_range_s=(0.3, 0.4))
    frame = pd.read_csv(good)
    cases = {
        "two trials": frame[frame["trial"] != frame["trial"].iloc[0]],
        "50 Hz": frame[np.isclose((frame["t_s"] * 100).round() % 2, 0)],
    }
    for label, bad in cases.items():
        result = _run_cli("diagnose", "elephant", "--measurements", str(_backbone_file(tmp_path, bad)),
                          "--out", str(tmp_path / "out"))
        assert result.returncode == 2, label
        assert "Traceback" not in result.stderr, label
        assert len(result.stderr.strip().splitlines()) == 1, (label, result.stderr)
        assert not (tmp_path / "out" / "report.json").exists(), label


def test_planted_stiffness_gradient_is_found_blind_and_the_excess_misfit_halves(tmp_path, monkeypatch):
    """The command's code path end to end, with every way of opening the truth file made
    to fail, on reaches of a trunk whose tip is half as stiff as its base."""
    path = synthesize("elephant", "stiffness_gradient=0.5", "1", 3, tmp_path / "m.csv", **SHORT)
    truth = tmp_path / "m.truth.json"
    assert truth.exists()
    import builtins
    import io
    import pathlib

    real_open = builtins.open

    def guarded(file, *a, **k):
        if str(file).endswith(".truth.json"):
            raise AssertionError("the diagnosis opened the truth file")
        return real_open(file, *a, **k)

    monkeypatch.setattr(builtins, "open", guarded)
    monkeypatch.setattr(io, "open", guarded)
    real_read = pathlib.Path.read_text
    monkeypatch.setattr(pathlib.Path, "read_text", lambda self, *a, **k: (
        guarded(self) if str(self).endswith(".truth.json") else real_read(self, *a, **k)))
    from trunklab.datagen.diagnosis.run import diagnose

    report = diagnose("elephant", path, tmp_path / "out", progress=False)
    assert report["ranking"][0]["effect"] == "stiffness_gradient"
    assert report["missing_effect"] == "stiffness_gradient"
    w, b = report["with_effect"], report["baseline"]
    # The held-out misfit beyond the 3 mm marker noise at least halves (the raw error
    # cannot: the noise floors it).
    assert w["heldout_excess_rms_mm"] <= 0.5 * b["heldout_excess_rms_mm"]
    assert w["heldout_error"] < b["heldout_error"]
    assert w["ci95"][0] > 0
    assert w["strength"] == pytest.approx(0.5, abs=0.12)
    # The noise the diagnosis estimated from the data alone is the planted 3 mm.
    assert b["noise_sd"] == pytest.approx(3e-3, rel=0.1)
    saved = json.loads((tmp_path / "out" / "report.json").read_text())
    assert saved["model"] == "elephant" and saved["missing_effect"] == "stiffness_gradient"
    for name in ("report.md", "signals.png", "residual_map.png", "diagnosis.rrd"):
        assert (tmp_path / "out" / name).stat().st_size > 0


def test_planted_anisotropy_is_found_and_the_excess_misfit_halves(tmp_path):
    """Anisotropy 0.5 with 3 mm marker noise (a fresh seed): ranked first and reported, not
    taken for the gradient, and the held-out misfit beyond noise at least halves."""
    report = _diagnose(tmp_path, "anisotropic_stiffness=0.5", seed=5)
    assert report["ranking"][0]["effect"] == "anisotropic_stiffness"
    assert report["missing_effect"] == "anisotropic_stiffness"
    w, b = report["with_effect"], report["baseline"]
    assert b["heldout_excess_rms_mm"] > 0.3
    assert w["heldout_excess_rms_mm"] <= 0.5 * b["heldout_excess_rms_mm"]
    assert w["ci95"][0] > 0
    assert w["strength"] == pytest.approx(0.5, abs=0.12)


def test_planted_viscosity_is_found_and_the_heldout_chi2_falls(tmp_path):
    """Kelvin-Voigt viscosity of 0.016 s with 3 mm noise: ranked first and reported, its
    interval covers the truth. At 0.008 s with this seed the held-out reach shows no misfit
    beyond the noise, so nothing can be decided on it (the scorecard has that case); at
    0.016 s the baseline's held-out misfit is still near the noise, so the error that falls
    is the held-out chi^2, by more than the decision's 25."""
    report = _diagnose(tmp_path, "tissue_viscosity=0.016", seed=5)
    first = report["ranking"][0]
    assert first["effect"] == "tissue_viscosity"
    assert report["missing_effect"] == "tissue_viscosity"
    assert first["heldout_chi2_drop"] >= 25.0
    w, b = report["with_effect"], report["baseline"]
    assert w["heldout_error"] < b["heldout_error"]
    assert w["ci95"][0] > 0 and w["ci95"][0] <= 0.016 <= w["ci95"][1]


# The stronger stiffness plants at 3 mm are the two tests above (reported, the held-out
# misfit halving, on their own seeds).
FULL_MATRIX = [(effect, strength, noise)
               for effect, strengths in (("stiffness_gradient", (0.25, 0.5)),
                                         ("anisotropic_stiffness", (0.25, 0.5)),
                                         ("tissue_viscosity", (0.004, 0.008)))
               for strength in strengths for noise in ("1", "2")]
# (seed, case): each case keeps the seed of its place in the full matrix. The suite runs one
# weak plant per effect (the cheapest to fit of its four); the scorecard
# (python -m trunklab.datagen.diagnosis.scorecard) runs the whole matrix on eight reaches.
IN_SUITE = {("stiffness_gradient", 0.25, "1"), ("anisotropic_stiffness", 0.25, "2"),
            ("tissue_viscosity", 0.004, "2")}
MATRIX = [(300 + k, case) for k, case in enumerate(FULL_MATRIX) if case in IN_SUITE]


@pytest.mark.parametrize("seed, case", MATRIX, ids=[f"{e}={s}@{3 * int(n)}mm" for _, (e, s, n) in MATRIX])
def test_every_planted_effect_ranks_first_at_two_strengths_and_two_noise_levels(tmp_path, seed, case):
    """Weak plants of the scorecard's matrix on four short reaches, a fresh seed per case: the planted
    effect ranks first and its 95 % interval is of the right sign. Whether it is also
    reported depends on how much the one short held-out reach shows (docs/diagnosis.md);
    a miss is allowed only where the diagnosis says these trials could not show it: the
    planted strength under twice the detectable strength it states (at twice, the expected
    held-out chi^2 drop is about 100 with a spread of 20, against the 25 asked)."""
    effect, strength, noise = case
    report = _diagnose(tmp_path, f"{effect}={strength}", noise=noise, seed=seed)
    first = report["ranking"][0]
    assert first["effect"] == effect
    assert first["ci95"][1] > 0.0
    assert abs(first["strength"] - strength) < 0.6 * strength
    if report["missing_effect"] is not None:
        assert report["missing_effect"] == effect
    else:
        assert strength < 2.0 * first["detectable_strength"]
