"""What the elephant diagnosis does on PyElastica backbones: ``python tests/foreign/elephant_scorecard.py``.

Writes each case with :mod:`elephant_truth` (a PyElastica Cosserat rod, no trunklab code)
into a cache folder (generated once; ``--cache``, default ``.pytest_cache/d/elephant_truth``,
the folder the quick test uses), calibrates the baseline on the reference file (a null file
of the same rod, ``trunklab calibrate elephant``), runs ``trunklab diagnose elephant
--baseline CAL`` on every other file through ``trunklab.datagen.diagnosis.run.diagnose``
(progress and recording off; the truth file lies beside the measurements and is never
passed), and scores each report against the truth kept in memory here:

- a null file (other reaches, other seed) must report no effect;
- a planted file must name its effect, and its strength (relative to the reference, which is
  the planted strength: the reference is the null rod) should lie in the 95 % interval.

``--paper`` also diagnoses the null files without ``--baseline`` (relative to the paper's
uniform model), the case where a Cosserat rod's own stiffness profile shows as a gradient.
``--json OUT`` writes every row and the summary, rewritten after each case (a killed run
keeps what it finished; ``--skip N`` resumes after N cases). ``--quick``: two null and three
planted files.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import elephant_truth as et  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
REFERENCE = ("none", 0.0, 100)
NULLS = [("none", 0.0, s) for s in range(101, 107)]
PLANTED = [("stiffness_gradient", 0.3, 201), ("stiffness_gradient", 0.5, 202), ("tissue_viscosity", 0.02, 203),
           ("stiffness_gradient", 0.4, 204), ("tissue_viscosity", 0.03, 205), ("stiffness_gradient", 0.5, 206)]


def cases(quick: bool) -> list[tuple[str, float, int]]:
    nulls, planted = (NULLS[:2], PLANTED[:2] + PLANTED[2:3]) if quick else (NULLS, PLANTED)
    # interleaved, so that a partial run already shows both kinds
    out = []
    for i in range(max(len(nulls), len(planted))):
        out += planted[i:i + 1] + nulls[i:i + 1]
    return out


def calibration(cache: Path, reference: Path) -> Path:
    """The reference's calibration JSON under ``cache`` (computed once)."""
    from trunklab.datagen.diagnosis.elephant_calibration import calibrate_elephant
    from trunklab.datagen.diagnosis.run import load_elephant_measurements

    out = cache / (reference.stem + ".calibration.json")
    if not out.exists():
        backbone, _ = load_elephant_measurements(reference)
        report = calibrate_elephant(backbone, source=reference.name, progress=False)
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_text(json.dumps(report, indent=2))
        tmp.replace(out)
    return out


def score(case, report: dict, seconds: float, relative_to: str) -> dict:
    variant, strength, seed = case
    w = report["with_effect"]
    truth = None if variant == "none" else variant
    row = {"variant": variant, "planted_strength": strength, "seed": seed, "relative_to": relative_to,
           "missing_effect": report["missing_effect"], "correct": report["missing_effect"] == truth,
           "strength": None if w is None else w["strength"], "ci95": None if w is None else w["ci95"],
           "baseline_chi2_per_dof": report["baseline"]["chi2_per_dof"],
           "baseline_heldout_chi2_per_dof": report["baseline"].get("heldout_chi2_per_dof"),
           "leader": report["ranking"][0]["effect"] if report["ranking"] else None,
           "leader_strength": report["ranking"][0]["strength"] if report["ranking"] else None,
           "leader_ci95": report["ranking"][0]["ci95"] if report["ranking"] else None,
           "ranking": [{k: r.get(k) for k in ("effect", "strength", "ci95", "accepted", "rejected_because",
                                              "delta_aicc", "heldout_chi2_drop", "strength_sd_parts")}
                       for r in report["ranking"]],
           "seconds": seconds}
    if truth is not None and w is not None and w["effect"] == truth:
        row["covered"] = bool(w["ci95"][0] <= strength <= w["ci95"][1])
    return row


def summary(rows: list[dict]) -> dict:
    def part(kind):
        mine = [r for r in rows if (r["variant"] == "none") == (kind == "null") and r["relative_to"] == "reference"]
        return {"n": len(mine), "correct": sum(r["correct"] for r in mine),
                "covered": sum(bool(r.get("covered")) for r in mine),
                "n_with_interval": sum("covered" in r for r in mine)}

    paper = [r for r in rows if r["relative_to"] == "paper"]
    return {"null": part("null"), "planted": part("planted"),
            "paper_relative_null": {"n": len(paper), "false_alarms": sum(not r["correct"] for r in paper)},
            "crashed": 0, "seconds": sum(r["seconds"] for r in rows)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--paper", action="store_true", help="also diagnose the null files without --baseline")
    parser.add_argument("--json", default=None)
    parser.add_argument("--cache", default=str(REPO / ".pytest_cache" / "d" / "elephant_truth"))
    parser.add_argument("--skip", type=int, default=0, help="leave out the first N cases (a resumed run)")
    args = parser.parse_args(argv)
    from trunklab.datagen.diagnosis.run import diagnose

    cache = Path(args.cache)
    start = time.perf_counter()
    reference = et.cached(cache, *REFERENCE)
    cal = calibration(cache, reference)
    cal_data = json.loads(cal.read_text())
    print(f"reference {reference.name}: calibrated in {time.perf_counter() - start:.0f} s, "
          f"{json.dumps(cal_data['parameters'])}", flush=True)
    rows = []
    todo = [(c, "reference") for c in cases(args.quick)][args.skip:]
    if args.paper:
        todo += [(c, "paper") for c in cases(args.quick) if c[0] == "none"]
    with tempfile.TemporaryDirectory() as tmp:
        for case, relative_to in todo:
            path = et.cached(cache, *case)
            t0 = time.perf_counter()
            report = diagnose("elephant", path, Path(tmp) / f"{path.stem}_{relative_to}", progress=False,
                              recording=False, baseline=cal if relative_to == "reference" else None)
            row = score(case, report, time.perf_counter() - t0, relative_to)
            rows.append(row)
            found = "" if row["strength"] is None else (
                f" = {row['strength']:.3g} [{row['ci95'][0]:.3g}, {row['ci95'][1]:.3g}]")
            print(f"{case[0]}={case[1]:g} seed {case[2]} ({relative_to}): missing {row['missing_effect']}{found}; "
                  f"leader {row['leader']} = {row['leader_strength']:.3g}; baseline chi2/dof "
                  f"{row['baseline_chi2_per_dof']:.3g}; {'ok' if row['correct'] else 'WRONG'} "
                  f"({row['seconds']:.0f} s)", flush=True)
            if args.json:
                _write(args.json, {"calibration": cal_data["parameters"], "calibration_fit": cal_data["fit"],
                                   "calibration_heldout": cal_data["heldout"], "rows": rows,
                                   "summary": summary(rows)})
    print(json.dumps(summary(rows), indent=1))
    return 0


def _write(path, document) -> None:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(document, indent=2))
    tmp.replace(out)


if __name__ == "__main__":
    raise SystemExit(main())
