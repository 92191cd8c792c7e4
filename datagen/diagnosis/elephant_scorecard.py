"""Score the elephant diagnosis on planted effects: ``python -m trunklab.datagen.diagnosis.elephant_scorecard``.

Plants each elephant effect at two strengths and two marker-noise levels, plus null data,
with a fresh seed per case, runs the whole diagnosis on each file (blind: the truth stays
in memory here) and prints one row per case and the totals: top-1 accuracy, detections,
false alarms on null data, strength error and whether the 95 % interval covers the truth,
the held-out misfit beyond noise before and after, and the held-out chi^2 drop measured
against the one the fit's information predicts (decide.heldout_information), with the
strength these trials could detect. Each case is minutes of rod-model
runs, so this is kept out of the test suite.

Options: ``--trials N`` (default 8 reaches of 1-3 s, as ``trunklab synth`` writes them;
``--short`` uses 4 reaches of 1-1.4 s, as the tests do); ``--only EFFECT``;
``--strengths S1,S2,...`` (with ``--only``: plant these strengths instead, for a detection
limit); ``--json OUT``.
"""

from __future__ import annotations

from trunklab.datagen.diagnosis.report import print_scorecard

import argparse
import json
import tempfile
import time
from pathlib import Path

STRENGTHS = {
    "stiffness_gradient": (0.25, 0.5),
    "anisotropic_stiffness": (0.25, 0.5),
    "tissue_viscosity": (0.004, 0.008),
}
NOISE_SCALES = ("1", "2")  # 3 mm and 6 mm per coordinate
N_NULL_PER_NOISE = 1


def run(n_trials: int = 8, short: bool = False, only: str | None = None,
        strengths: tuple[float, ...] | None = None) -> dict:
    from trunklab.datagen.diagnosis.elephant_loop import run_elephant_loop
    from trunklab.datagen.measurements.elephant_backbone import load_elephant_backbone
    from trunklab.datagen.measurements.synthesize import synthesize

    options = {"n_trials": 4, "duration_range_s": (1.0, 1.4)} if short else {"n_trials": n_trials}
    planted = {only: strengths} if strengths else STRENGTHS
    cases = [(e, s, n) for e, ss in planted.items() if only in (None, e) for s in ss for n in NOISE_SCALES]
    if only in (None, "none"):
        cases += [(None, 0.0, n) for n in NOISE_SCALES for _ in range(N_NULL_PER_NOISE)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed, (effect, strength, noise) in enumerate(cases, start=100):
            hidden = "none" if effect is None else f"{effect}={strength}"
            path = synthesize("elephant", hidden, noise, seed, Path(tmp) / f"c{seed}.parquet", **options)
            start = time.perf_counter()
            report = run_elephant_loop(load_elephant_backbone(path), progress=False)
            seconds = time.perf_counter() - start
            w, b = report["with_effect"], report["baseline"]
            row = {"hidden": hidden, "noise": noise, "seconds": seconds,
                   "ranked_first": report["ranking"][0]["effect"], "found": report["missing_effect"],
                   "heldout_excess_mm_before": b["heldout_excess_rms_mm"],
                   "heldout_excess_mm_after": None if w is None else w["heldout_excess_rms_mm"],
                   "reaches_simulated": report["n_simulations"]}
            cv = report.get("crossvalidation")
            if cv:
                row.update(crossvalidated=cv["effect"], folds_chi2_drop=cv["heldout_chi2_drop"],
                           folds_strengths=[f["strength"] for f in cv["folds"]])
            if effect is not None:
                planted = next(r for r in report["ranking"] if r["effect"] == effect)
                row.update(strength=planted["strength"], ci95=planted["ci95"],
                           covered=planted["ci95"][0] <= strength <= planted["ci95"][1],
                           heldout_chi2_drop=planted["heldout_chi2_drop"],
                           expected_heldout_chi2_drop=planted["expected_heldout_chi2_drop"],
                           detectable_strength=planted["detectable_strength"])
            rows.append(row)
            print(json.dumps(row), flush=True)
    planted = [r for r, c in zip(rows, cases) if c[0] is not None]
    null = [r for r, c in zip(rows, cases) if c[0] is None]
    return {
        "cases": rows,
        "top1": sum(r["ranked_first"] == r["hidden"].split("=")[0] for r in planted),
        "detected": sum(r["found"] == r["hidden"].split("=")[0] for r in planted),
        "n_planted": len(planted),
        "false_alarms": sum(r["found"] is not None for r in null),
        "n_null": len(null),
        "ci_coverage": (sum(r["covered"] for r in planted) / len(planted)) if planted else None,
        "median_seconds": sorted(r["seconds"] for r in rows)[len(rows) // 2] if rows else None,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--short", action="store_true")
    parser.add_argument("--only", default=None)
    parser.add_argument("--strengths", default=None)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    if args.strengths and args.only not in STRENGTHS:
        parser.error("--strengths needs --only EFFECT (an elephant effect)")
    strengths = tuple(float(v) for v in args.strengths.split(",")) if args.strengths else None
    return print_scorecard(run(args.trials, args.short, args.only, strengths), args.json)


if __name__ == "__main__":
    raise SystemExit(main())
