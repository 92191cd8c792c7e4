"""Timing of whole diagnoses: ``run(quick) -> dict`` (used by ``trunklab bench``).

- human: one subject, five force levels, 2 s at 2 kHz (the bench protocol), a hidden
  ``stiffness_softening``; the time of ``diagnose`` from the file to the written report,
  recording included. Target: <= 60 s on 2 cores.
- elephant: eight reaching trials (target <= 120 s), when the elephant adapter is present.

Medians over ``repeats`` runs (1 when ``quick``). Synthesis is timed apart: it is not part
of a diagnosis. The true parameters are of the order of P1's calibration.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

HUMAN_TARGET_S = 60.0
ELEPHANT_TARGET_S = 120.0


def _median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def run(quick: bool = False) -> dict:
    from trunklab.datagen.diagnosis.run import diagnose
    from trunklab.datagen.human import TrunkParameters
    from trunklab.datagen.measurements.synth_human import HumanProtocol
    from trunklab.datagen.measurements.synthesize import synthesize

    repeats = 1 if quick else 3
    figures: dict = {"repeats": repeats}
    params = TrunkParameters(stiffness_scale=1.8, mass_scale=0.35, damping_ratio=0.24)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "human.parquet"
        start = time.perf_counter()
        synthesize("human", "stiffness_softening=0.15", "1", 0, path, protocol=HumanProtocol(),
                   params=params)
        figures["human_synthesis_s"] = time.perf_counter() - start
        seconds, report = _median_time(
            lambda: diagnose("human", path, Path(tmp) / "out", progress=False), repeats)
        figures.update({
            "human_diagnosis_s": seconds,
            "human_target_s": HUMAN_TARGET_S,
            "human_within_target": seconds <= HUMAN_TARGET_S,
            "human_found": report["missing_effect"],
            "human_heldout_before": report["baseline"]["heldout_error"],
            "human_heldout_after": (report["with_effect"] or {}).get("heldout_error"),
            "human_samples": 5 * 4001,
        })
        epath = Path(tmp) / "elephant.parquet"
        synthesize("elephant", "stiffness_gradient=0.5", "1", 0, epath, n_trials=8)
        # One run: a whole elephant diagnosis is itself minutes of rod-model runs.
        seconds, report = _median_time(
            lambda: diagnose("elephant", epath, Path(tmp) / "eout", progress=False), 1)
        figures.update({
            "elephant_diagnosis_s": seconds, "elephant_target_s": ELEPHANT_TARGET_S,
            "elephant_within_target": seconds <= ELEPHANT_TARGET_S,
            "elephant_found": report["missing_effect"],
            "elephant_strength": (report["with_effect"] or {}).get("strength"),
            "elephant_reaches_simulated": report.get("n_simulations"),
        })
    return figures


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
