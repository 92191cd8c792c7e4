"""Two effects planted together are found one after the other, and the held-out error falls
at each step; one planted effect stops the search after it (no second effect invented), and
the report and the recording show the error falling."""

from __future__ import annotations

import pytest

from trunklab.datagen.diagnosis.loop import run_loop
from trunklab.datagen.diagnosis.run import build_adapter
from trunklab.datagen.human import TrunkParameters
from trunklab.datagen.measurements.synth_human import HumanProtocol
from trunklab.datagen.measurements.synthesize import synthesize

# The diagnosis tests' protocol (tests/diagnosis/conftest.py) at 250 Hz: a stepwise diagnosis
# is several whole diagnoses (four here, and two refits), and half the samples halve each;
# the trunk's modes of interest lie below 20 Hz.
STEP_PROTOCOL = HumanProtocol(force_levels_N=(60.0, 100.0, 140.0), duration_s=1.0, sample_rate_hz=250.0,
                              onset_s=0.05, rise_s=0.03, release_s=0.5)
TRUE_PARAMETERS = TrunkParameters(stiffness_scale=1.8, mass_scale=0.35, damping_ratio=0.24)


@pytest.fixture
def synth_steps(tmp_path):
    def make(hidden, seed):
        return synthesize("human", hidden, "1", seed, tmp_path / "m.parquet", protocol=STEP_PROTOCOL,
                          params=TRUE_PARAMETERS)
    return make


def test_two_planted_effects_are_accepted_in_turn_and_the_error_falls(synth_steps):
    planted = {"stiffness_softening": 0.3, "coulomb_friction": 15.0}
    path = synth_steps([f"{k}={v}" for k, v in planted.items()], seed=7)
    adapter, _ = build_adapter("human", path)
    report = run_loop(adapter, progress=False)
    found = {m["effect"]: m for m in report["missing_effects"]}
    assert set(found) == set(planted)
    assert report["missing_effect"] == report["missing_effects"][0]["effect"]
    for effect, strength in planted.items():
        assert found[effect]["strength"] == pytest.approx(strength, rel=0.25)
    # The held-out error after each step, then after the joint refit of both strengths.
    errors = [report["missing_effects"][0]["heldout_error_before"]] + \
             [m["heldout_error"] for m in report["missing_effects"]] + [report["steps"][-1]["heldout_error_joint"]]
    assert errors[3] <= errors[2] < errors[1] < errors[0]
    assert errors[3] < 0.25 * errors[0]
    assert [s["missing_effect"] for s in report["steps"]][-1] is None  # the last step found nothing


def test_one_effect_stops_the_search_and_the_report_shows_the_error_falling(synth_steps, tmp_path):
    """One planted effect: the step after it accepts nothing (no second effect invented).
    Written by the command's writer: report.md's step table, error_steps.png, and the
    held-out error by step in the recording, read back."""
    from trunklab.datagen.diagnosis.report import write_report
    from trunklab.datagen.viz.readback import read_rrd, scalar_values

    adapter, _ = build_adapter("human", synth_steps("coulomb_friction=15", seed=9))
    report = write_report(run_loop(adapter, progress=False), tmp_path / "out")
    assert [m["effect"] for m in report["missing_effects"]] == ["coulomb_friction"]
    assert len(report["steps"]) == 2 and report["steps"][1]["missing_effect"] is None
    assert "## Missing effects, step by step" in (tmp_path / "out" / "report.md").read_text()
    assert (tmp_path / "out" / "error_steps.png").stat().st_size > 0
    steps = scalar_values(read_rrd(tmp_path / "out" / "diagnosis.rrd")["/diagnosis/human/heldout_error_by_step"])
    first = report["missing_effects"][0]
    assert steps.tolist() == pytest.approx([first["heldout_error_before"], first["heldout_error"]])
    assert steps[1] < steps[0]
