"""Score the diagnosis on planted effects: ``python -m trunklab.datagen.diagnosis.scorecard``.

Plants every human effect at several strengths and noise levels, plus null data, with fresh
seeds, runs the whole diagnosis on each file (blind: the truth stays in memory here), and
reports: top-1 accuracy (the planted effect ranks first), detection rate (it is reported as
missing_effect), the false-alarm rate on null data, the relative error of the fitted
strength, the coverage of its 95 % interval, and the held-out error before and after.

Options: ``--full`` uses the bench protocol (five force levels, 2 s at 2 kHz) instead of
the quick one (three levels, 1 s at 1 kHz); ``--json OUT`` writes the figures.
"""

from __future__ import annotations

from trunklab.datagen.diagnosis.report import print_scorecard

import argparse
import tempfile
from pathlib import Path

import numpy as np
from trunklab.datagen.progress import progress_bar

STRENGTHS = {
    "stiffness_softening": (0.03, 0.1, 0.3),
    "quadratic_damping": (60.0, 200.0, 600.0),
    "coulomb_friction": (1.0, 3.0, 8.0),
}
NOISE_SCALES = ("1", "4")
N_NULL_PER_NOISE = 3


def protocol(full: bool):
    from trunklab.datagen.measurements.synth_human import HumanProtocol

    if full:
        return HumanProtocol()
    return HumanProtocol(force_levels_N=(60.0, 100.0, 140.0), duration_s=1.0,
                         sample_rate_hz=1000.0, onset_s=0.05, rise_s=0.03, release_s=0.5)


def run(full: bool = False, progress: bool = True) -> dict:
    from trunklab.datagen.diagnosis.loop import run_loop
    from trunklab.datagen.diagnosis.run import build_adapter
    from trunklab.datagen.human import TrunkParameters
    from trunklab.datagen.measurements.synthesize import synthesize

    params = TrunkParameters(stiffness_scale=1.8, mass_scale=0.35, damping_ratio=0.24)
    cases = [(e, s, n) for e, ss in STRENGTHS.items() for s in ss for n in NOISE_SCALES]
    cases += [(None, 0.0, n) for n in NOISE_SCALES for _ in range(N_NULL_PER_NOISE)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed, (effect, strength, noise) in enumerate(progress_bar(cases, enabled=progress,
                                                                desc="scorecard")):
            hidden = "none" if effect is None else f"{effect}={strength}"
            path = synthesize("human", hidden, noise, 1000 + seed, Path(tmp) / f"m{seed}.parquet",
                              protocol=protocol(full), params=params)
            adapter, _ = build_adapter("human", path)
            report = run_loop(adapter, progress=False)
            w = report["with_effect"]
            planted = next((r for r in report["ranking"] if r["effect"] == effect), None)
            rows.append({
                "planted": effect, "strength": strength, "noise": noise,
                "top1": report["ranking"][0]["effect"], "reported": report["missing_effect"],
                "fitted_strength": None if planted is None else planted["strength"],
                "ci95": None if planted is None else planted["ci95"],
                "heldout_chi2_drop": None if planted is None else planted["heldout_chi2_drop"],
                "expected_heldout_chi2_drop": None if planted is None else planted["expected_heldout_chi2_drop"],
                "detectable_strength": None if planted is None else planted["detectable_strength"],
                "heldout_before": report["baseline"]["heldout_error"],
                "heldout_after": None if w is None else w["heldout_error"],
            })
    return summarise(rows)


def summarise(rows: list[dict]) -> dict:
    planted = [r for r in rows if r["planted"] is not None]
    null = [r for r in rows if r["planted"] is None]
    theta_err = [abs(r["fitted_strength"] / r["strength"] - 1) for r in planted]
    covered = [r["ci95"][0] <= r["strength"] <= r["ci95"][1] for r in planted]
    detected = [r for r in planted if r["reported"] == r["planted"]]
    ratio = [r["heldout_after"] / r["heldout_before"] for r in detected]
    per_effect = {}
    for effect in sorted({r["planted"] for r in planted}):
        mine = [r for r in planted if r["planted"] == effect]
        per_effect[effect] = {
            "top1_accuracy": float(np.mean([r["top1"] == effect for r in mine])),
            "detection_rate": float(np.mean([r["reported"] == effect for r in mine])),
            "median_relative_strength_error": float(np.median(
                [abs(r["fitted_strength"] / r["strength"] - 1) for r in mine])),
        }
    return {
        "n_planted": len(planted),
        "n_null": len(null),
        "top1_accuracy": float(np.mean([r["top1"] == r["planted"] for r in planted])),
        "detection_rate": float(len(detected) / max(len(planted), 1)),
        "false_alarm_rate": float(np.mean([r["reported"] is not None for r in null])) if null else None,
        "median_relative_strength_error": float(np.median(theta_err)),
        "ci95_coverage": float(np.mean(covered)),
        "median_heldout_after_over_before": float(np.median(ratio)) if ratio else None,
        "median_heldout_before": float(np.median([r["heldout_before"] for r in planted])),
        "median_heldout_after": float(np.median([r["heldout_after"] for r in detected])) if detected else None,
        "null_median_heldout": float(np.median([r["heldout_before"] for r in null])) if null else None,
        "per_effect": per_effect,
        "cases": rows,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m trunklab.datagen.diagnosis.scorecard")
    parser.add_argument("--full", action="store_true", help="2 s at 2 kHz, five force levels")
    parser.add_argument("--json", default=None, help="write the figures here")
    args = parser.parse_args(argv)
    return print_scorecard(run(full=args.full), args.json)


if __name__ == "__main__":
    raise SystemExit(main())
