"""The example plug-ins, planted with ``trunklab synth --effects`` and found blind with
``trunklab diagnose --effects``: the user's effect is one more candidate, ranked and judged
on held-out data like the library's, and the truth file is gone before the diagnosis runs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "plugins"


def _cli(*args):
    result = subprocess.run([sys.executable, "-m", "trunklab.datagen.cli", *map(str, args)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    return result


@pytest.mark.parametrize("model, plugin, planted, synth_options", [
    ("human", "human_exponential_stiffening.py", ("exponential_stiffening", 0.3),
     # 250 Hz still resolves the 2-4 Hz trunk; a plug-in runs the Python Newmark, so the
     # samples are the test's cost.
     ["--force-levels", "60,100,140", "--duration-s", "1.0", "--sample-rate-hz", "250"]),
    ("elephant", "elephant_ventral_softening.py", ("ventral_softening", 0.3),
     ["--trials", "3", "--reach-s", "0.8,1.0"]),
])
def test_example_plugin_is_planted_and_found_blind(tmp_path, model, plugin, planted, synth_options):
    effect, strength = planted
    measurements = tmp_path / "m.csv"
    _cli("synth", model, "--effects", EXAMPLES / plugin, "--hidden", f"{effect}={strength}",
         "--seed", 3, "--out", measurements, *synth_options)
    (tmp_path / "m.truth.json").unlink()
    _cli("diagnose", model, "--effects", EXAMPLES / plugin, "--measurements", measurements,
         "--out", tmp_path / "diag", "--no-progress")
    report = json.loads((tmp_path / "diag" / "report.json").read_text())
    assert report["missing_effect"] == effect
    assert report["ranking"][0]["effect"] == effect
    # Within 5 % of the planted strength (the scorecards measure the intervals' coverage;
    # one file says little about it).
    assert abs(report["with_effect"]["strength"] - strength) < 0.05 * strength
    assert report["with_effect"]["heldout_error"] < 0.5 * report["baseline"]["heldout_error"]
