"""What the human diagnosis does on foreign truth data: ``python tests/foreign/scorecard.py``.

Writes each case with :mod:`human_truth` (simulators that are not trunklab's) into a
temporary folder, runs ``trunklab diagnose human`` on the measurement file through
``trunklab.datagen.diagnosis.run.diagnose`` (progress and recording off; the truth file is
written beside the measurements, as ``trunklab synth`` does, and never passed), and scores
the report against the truth kept in memory here.

Options: ``--quick`` (one structure: a null file and the three library effects at the
stronger strength, about 4 diagnoses), ``--json OUT`` (every row and the summary),
``--only STRUCTURE`` (restrict to one structure), ``--cases I,J,...`` (only these cases of
the full list, numbered from 0 in its order, each with its own seed as in the full run).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import human_truth as ht  # noqa: E402

LOW_NOISE, HIGH_NOISE = 1.0, 3.0
RULE_SHARE, RULE_CHI2_DROP = 0.5, 25.0   # the held-out rule of docs/diagnosis.md, step 5
# The kit's name for a planted effect where it names that physics otherwise (linear elements).
KIT_NAME = {"maxwell_relaxation": "viscoelastic_relaxation", "delayed_reflex": "reflex_feedback"}
# The kind of discovered term that is the planted physics (report.json `discovered`): a stop
# is a stiffening, Dahl's presliding friction a hysteresis.
DISCOVERY_KIND = {"maxwell_relaxation": "relaxation", "delayed_reflex": "delayed_feedback",
                  "contact_stop": "stiffening", "dahl_friction": "hysteresis"}


def cases(quick: bool) -> list[dict]:
    """(structure, effect, strength, noise_scale) of every case, with a fixed seed each."""
    out = []

    def add(structure, effect=None, strength=0.0, noise=LOW_NOISE):
        out.append({"structure": structure, "effect": effect, "strength": strength,
                    "noise_scale": noise, "seed": 7100 + len(out)})

    if quick:
        add("sdof")
        for e, (_, strong) in ht.LIBRARY_EFFECTS.items():
            add("sdof", e, strong)
        return out
    # In order of what a partial run should already show: the structure closest to the
    # library's picture first, then the other structures, then the weaker plants and more noise.
    add("sdof")
    for e, (_, strong) in ht.LIBRARY_EFFECTS.items():
        add("sdof", e, strong)
    for e, (_, strong) in ht.OUTSIDE_EFFECTS.items():
        add("sdof", e, strong)
    for structure in ("two_dof", "pad"):
        add(structure)
        for e, (_, strong) in ht.LIBRARY_EFFECTS.items():
            add(structure, e, strong)
    for e, (weak, _) in ht.LIBRARY_EFFECTS.items():
        add("sdof", e, weak)
    add("sdof", noise=HIGH_NOISE)
    for e, (_, strong) in ht.LIBRARY_EFFECTS.items():
        add("sdof", e, strong, HIGH_NOISE)
    return out


def _f(x):
    return None if x is None else float(x)


def score_case(case: dict, report: dict, wall_s: float) -> dict:
    base = report["baseline"]
    ranking = report["ranking"]
    top = ranking[0] if ranking else None
    expected = KIT_NAME.get(case["effect"], case["effect"])
    planted = next((r for r in ranking if r["effect"] == expected), None)
    reported = report["missing_effect"]
    stage = report.get("linear_stage") or {}
    named = (stage.get("linear_elements") or {}).get(stage.get("chosen"))
    rep_entry = next((r for r in ranking if r["effect"] == reported), None) if reported else None
    row = {
        **case,
        "in_library": None if case["effect"] is None else case["effect"] in ht.LIBRARY_EFFECTS,
        "chi2_per_dof": _f(base["chi2_per_dof"]),
        "error": _f(base["error"]),
        "heldout_error": _f(base["heldout_error"]),
        "heldout_chi2_per_dof": _f(base.get("heldout_chi2_per_dof")),
        "noise_sd_mm": None if base.get("noise_sd") is None else 1e3 * float(base["noise_sd"]),
        "missing_effect": reported,
        "expected": expected,
        "missing_effects": [m["effect"] for m in report.get("missing_effects", [])],
        "linear_baseline": stage.get("chosen"),
        "discovered": [(t["kind"], t["term"], round(t["coefficient"], 4))
                       for t in (report.get("discovered") or {}).get("terms", [])],
        "discovered_excess_explained": _f((report.get("discovered") or {}).get("heldout_excess_explained")),
        "discovered_kind": (report.get("discovered") or {}).get("dominant_kind"),
        "discovered_heldout_error": _f((report.get("discovered") or {}).get("heldout_error")),
        "expected_kind": DISCOVERY_KIND.get(case["effect"]),
        "top": named["effect"] if named is not None else (None if top is None else top["effect"]),
        "top_heldout_excess_explained": None if top is None else _f(top.get("heldout_excess_explained")),
        "top_rejected_because": None if top is None else top.get("rejected_because"),
        "wall_s": wall_s,
    }
    if named is not None and named["effect"] == reported:  # a linear element: the stage's rule
        row["reported_passes_rule_recomputed"] = named["heldout_chi2_drop"] >= RULE_CHI2_DROP
    if named is not None and named["effect"] == expected:
        row.update({"fitted_strength": _f(named["strength"]), "fitted_ci95": named["ci95"],
                    "heldout_error_with": _f(named["heldout_error"]),
                    "shape_parameter": _f(named.get("time_constant_s", named.get("latency_s")))})
    elif planted is not None:
        row.update({
            "fitted_strength": _f(planted["strength"]),
            "fitted_ci95": planted.get("ci95"),
            "heldout_error_with": _f(planted["heldout_error"]),
            "heldout_excess_explained": _f(planted.get("heldout_excess_explained")),
            "heldout_chi2_drop": _f(planted.get("heldout_chi2_drop")),
        })
    if rep_entry is not None:
        share = rep_entry.get("heldout_excess_explained")
        drop = rep_entry.get("heldout_chi2_drop")
        row["reported_passes_rule_recomputed"] = (share is not None and drop is not None
                                                  and share >= RULE_SHARE and drop >= RULE_CHI2_DROP)
        row["reported_heldout_error_with"] = _f(rep_entry["heldout_error"])
    return row


def run(quick: bool = False, only: str | None = None, log=sys.stderr, json_out: Path | None = None,
        picked: list[int] | None = None) -> dict:
    from trunklab.datagen.diagnosis.run import diagnose

    todo = [c for i, c in enumerate(cases(quick)) if (only is None or c["structure"] == only)
            and (picked is None or i in picked)]
    rows = []
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i, case in enumerate(todo):
            meas, _truth = ht.write_case(Path(tmp) / f"case{i:02d}.csv", case["structure"],
                                         case["effect"], case["strength"], case["noise_scale"],
                                         case["seed"])
            t0 = time.perf_counter()
            try:
                report = diagnose("human", meas, Path(tmp) / f"diag{i:02d}", progress=False,
                                  recording=False)
                row = score_case(case, report, time.perf_counter() - t0)
            except Exception as exc:  # a failure is a result too
                row = {**case, "failed": f"{type(exc).__name__}: {exc}",
                       "wall_s": time.perf_counter() - t0}
            rows.append(row)
            print(f"[{i + 1}/{len(todo)}] {case['structure']} {case['effect']}={case['strength']:g} "
                  f"x{case['noise_scale']:g}: chi2/dof {row.get('chi2_per_dof')}, top {row.get('top')}, "
                  f"reported {row.get('missing_effect')}, {row['wall_s']:.1f} s", file=log, flush=True)
            if json_out is not None:   # rows so far, so that a cut-short run still counts
                _dump(json_out, {"rows": rows, "summary": summarise(rows), "partial": True,
                                 "total_s": time.perf_counter() - t_all, "quick": quick})
    return {"rows": rows, "summary": summarise(rows), "total_s": time.perf_counter() - t_all,
            "quick": quick}


def _dump(path: Path, result: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2, default=str), encoding="utf-8")


def _rate(k, n):
    return f"{k}/{n}" + (f" ({100 * k / n:.0f} %)" if n else "")


def summarise(rows: list[dict]) -> dict:
    ok = [r for r in rows if "failed" not in r]
    nulls = [r for r in ok if r["effect"] is None]
    lib = [r for r in ok if r["in_library"]]
    lib_low = [r for r in lib if r["noise_scale"] == LOW_NOISE]
    out_lib = [r for r in ok if r["in_library"] is False]
    walls = [r["wall_s"] for r in ok]

    def halved(r):
        return r.get("heldout_excess_explained") is not None and r["heldout_excess_explained"] >= 0.5

    def discovered_right(r):
        return (r.get("discovered_kind") == r.get("expected_kind") and r.get("discovered_excess_explained") is not None
                and r["discovered_excess_explained"] >= 0.5)

    # Discovery is needed where neither the library nor the linear stage named the physics.
    needed = [r for r in out_lib if r["missing_effect"] != r.get("expected")]
    said = {}
    named_right = sum(r["missing_effect"] == r.get("expected") for r in out_lib)
    for r in out_lib:
        said[r["missing_effect"] or "none"] = said.get(r["missing_effect"] or "none", 0) + 1
    return {
        "cases": len(rows), "failed": len(rows) - len(ok),
        "null_false_alarms": _rate(sum(r["missing_effect"] is not None for r in nulls), len(nulls)),
        "null_chi2_per_dof": [round(r["chi2_per_dof"], 2) for r in nulls],
        "null_chi2_le_2": _rate(sum(r["chi2_per_dof"] <= 2 for r in nulls), len(nulls)),
        "null_any_effect_named": _rate(sum(bool(r.get("missing_effects")) for r in nulls), len(nulls)),
        "library_top1": _rate(sum(r["top"] == r["effect"] for r in lib), len(lib)),
        "library_top1_low_noise": _rate(sum(r["top"] == r["effect"] for r in lib_low), len(lib_low)),
        "library_reported": _rate(sum(r["missing_effect"] == r["effect"] for r in lib), len(lib)),
        "library_reported_low_noise": _rate(sum(r["missing_effect"] == r["effect"] for r in lib_low),
                                            len(lib_low)),
        "library_top1_and_halved_low_noise": _rate(
            sum(r["top"] == r["effect"] and halved(r) for r in lib_low), len(lib_low)),
        "library_wrong_effect_reported": _rate(
            sum(r["missing_effect"] not in (None, r["effect"]) for r in lib), len(lib)),
        "outside_reported_as_library_effect": _rate(
            sum(r["missing_effect"] not in (None, r.get("expected")) for r in out_lib), len(out_lib)),
        "outside_reported_failing_rule_recomputed": _rate(
            sum(r["missing_effect"] is not None and not r.get("reported_passes_rule_recomputed")
                for r in out_lib), len(out_lib)),
        "outside_what_is_said": said,
        "outside_named_right": _rate(named_right, len(out_lib)),
        "outside_discovery_needed_right_kind_and_halved": _rate(sum(map(discovered_right, needed)), len(needed)),
        "outside_named_or_discovered_right": _rate(
            sum(r["missing_effect"] == r.get("expected") or discovered_right(r) for r in out_lib), len(out_lib)),
        "discovered_on_null_files": _rate(sum(bool(r.get("discovered")) for r in nulls), len(nulls)),
        "discovered_on_library_cases": _rate(sum(bool(r.get("discovered")) for r in lib), len(lib)),
        "wall_s_median": round(statistics.median(walls), 1) if walls else None,
        "wall_s_max": round(max(walls), 1) if walls else None,
        "wall_le_60s": _rate(sum(w <= 60 for w in walls), len(walls)),
    }


def _fmt(x, spec=".3g"):
    if x is None:
        return "-"
    if isinstance(x, float):
        return "nan" if math.isnan(x) else format(x, spec)
    return str(x)


def _discovered(r: dict) -> str:
    terms = r.get("discovered") or []
    if not terms:
        return "none"
    share = r.get("discovered_excess_explained")
    lead = f"**{r['discovered_kind']}**: " if r.get("discovered_kind") else ""
    after = r.get("discovered_heldout_error")
    return lead + "; ".join(f"{kind} {term} {coef:.3g}" for kind, term, coef in terms) + (
        "" if share is None else f" ({share:.2f}" + ("" if after is None else f", held-out {after:.3g}") + ")")


def table(rows: list[dict]) -> str:
    head = ("| structure | planted | strength | noise | chi2/dof | error | held-out error | "
            "reported | ranked first | strength refitted [95 % CI] | held-out error with | "
            "excess explained | discovered | wall s |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        if "failed" in r:
            lines.append(f"| {r['structure']} | {r['effect'] or 'none'} | {r['strength']:g} | "
                         f"x{r['noise_scale']:g} | failed: {r['failed']} |" + " |" * 9
                         + f" {r['wall_s']:.1f} |")
            continue
        ci = r.get("fitted_ci95")
        refit = "-" if r.get("fitted_strength") is None else (
            _fmt(r["fitted_strength"]) + ("" if not ci else f" [{_fmt(ci[0])}, {_fmt(ci[1])}]"))
        lines.append(
            f"| {r['structure']} | {r['effect'] or 'none'} | {r['strength']:g} | x{r['noise_scale']:g} | "
            f"{_fmt(r['chi2_per_dof'])} | {_fmt(r['error'])} | {_fmt(r['heldout_error'])} | "
            f"{r['missing_effect'] or 'none'} | {r['top'] or '-'} | {refit} | "
            f"{_fmt(r.get('heldout_error_with'))} | {_fmt(r.get('heldout_excess_explained'), '.2f')} | "
            f"{_discovered(r)} | {r['wall_s']:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--only", choices=sorted(ht.STRUCTURES))
    ap.add_argument("--cases", help="comma-separated case numbers of the full list (from 0)")
    ap.add_argument("--table", type=Path, help="print the table and summary of a --json file, run nothing")
    args = ap.parse_args(argv)
    try:
        picked = None if args.cases is None else [int(c) for c in args.cases.split(",") if c.strip()]
    except ValueError:
        ap.error(f"--cases {args.cases!r}: expected comma-separated integers")
    if args.table:
        saved = json.loads(args.table.read_text(encoding="utf-8"))
        print(table(saved["rows"]))
        print()
        for key, value in summarise(saved["rows"]).items():
            print(f"- {key}: {value}")
        return 0
    result = run(quick=args.quick, only=args.only, json_out=args.json, picked=picked)
    print(table(result["rows"]))
    print()
    for key, value in result["summary"].items():
        print(f"- {key}: {value}")
    print(f"- total: {result['total_s']:.0f} s")
    if args.json:
        _dump(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
