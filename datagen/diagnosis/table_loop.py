"""``trunklab diagnose human`` on a summary table (seed 000's Table 2, or a file like it).

Contract: :func:`is_summary_table` says whether a measurement file has the summary table's
columns (``trunklab.datagen.measurements.schemas.HUMAN_TABLE``) rather than a time series;
:func:`run_table` diagnoses it and returns the report dict :func:`write_table_report` writes
as DIR/report.json, report.md, table_fit.png and diagnosis.rrd.

The fits are :func:`trunklab.datagen.diagnosis.table2.diagnose_table`'s: one linear parameter
set per subject, each candidate refitted jointly with it, model rows identified exactly as
the experiment identified its responses. The ranking, its sort rule and the report's shape
are the diagnosis core's (:mod:`trunklab.datagen.diagnosis.core`). What differs, and why:
with two or three usable rows per subject there is nothing to hold out (one row left out
leaves a candidate with more parameters than numbers), so ``baseline.heldout_error`` is null,
no candidate can pass the held-out rule and ``missing_effect`` is null; the ranking is the
in-sample chi^2 drop (``delta_aicc``), and report.md says what it points to, not a decision.
Errors are the relative RMS of the table's identified quantities (d0/F, f_d, zeta) at the
usable rows.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from trunklab.datagen.diagnosis.core import assemble_report, choose, delta_aicc, rank
from trunklab.datagen.diagnosis.decide import Decision, interval95
from trunklab.datagen.diagnosis.outcome import CandidateOutcome, WithEffect
from trunklab.datagen.diagnosis.table2 import diagnose_table
from trunklab.datagen.effects.base import diagnosis_candidates
from trunklab.datagen.measurements.schemas import HUMAN_SERIES, HUMAN_TABLE

NO_HELDOUT = ("a summary table has two or three usable rows per subject: nothing can be "
              "held out, so nothing is decided; the ranking is by the in-sample chi^2")
# The table's identified quantities: column, label, unit. The linear model's value of each is
# under "linear_" + column, a candidate's under "model_" + column (table2._as_quantities).
QUANTITIES = (("compliance_mm_per_N", "d0/F", "mm/N"), ("wd_Hz", "f_d", "Hz"), ("damping_ratio", "zeta", "1"))


def is_summary_table(path: str | Path) -> bool:
    """True when the file has every summary-table column and no time column."""
    from trunklab.datagen.measurements.tables import table_columns

    columns = set(table_columns(path))  # the header alone: a large series is read once, by its loader
    return set(HUMAN_TABLE.columns) <= columns and HUMAN_SERIES.time_column not in columns


def _relative_rms(rows: list[dict], prefix: str) -> float:
    """Relative RMS of the model's identified quantities against the table's, over rows."""
    rel = [(r[prefix + q] - r[q]) / r[q] for r in rows for q, _, _ in QUANTITIES]
    return float(np.sqrt(np.mean(np.square(rel)))) if rel else math.nan


def _subjects(table: dict) -> dict:
    return {s: e for s, e in table["subjects"].items() if "linear_parameters" in e}


def _baseline(table: dict) -> dict:
    fitted = _subjects(table)
    rows = [r for e in fitted.values() for r in e["observed_vs_linear"]]
    n_values = 3 * len(rows)
    chi2 = sum(e["linear_chi2"] for e in fitted.values())
    return {
        "error": _relative_rms(rows, "linear_"),
        "heldout_error": None,
        "chi2_per_dof": chi2 / max(n_values - 3 * len(fitted), 1),
        "rss_m2": None,
        "heldout_chi2_per_dof": None,
        "parameters": {s: e["linear_parameters"] for s, e in fitted.items()},
        "noise_sd": table["observation_sd"],
        "fit_units": [f"{s} {f:g} N" for s, e in fitted.items() for f in e["fitted_force_levels_N"]],
        "heldout_units": [],
        "localise": {s: {"residual_trend_vs_force": e["residual_trend_vs_force"]} for s, e in fitted.items()},
        "localise_heldout": None,
        "rows": {s: e["rows"] for s, e in table["subjects"].items()},
    }


def _outcome(name: str, table: dict, base_chi2: float) -> CandidateOutcome:
    fitted = _subjects(table)
    entries = {s: next(c for c in e["candidates"] if c["effect"] == name) for s, e in fitted.items()}
    rows = [r for s, e in fitted.items() for r in entries[s]["rows"]]
    chi2 = sum(c["chi2"] for c in entries.values())
    # One strength per subject; the pooled figure is their inverse-variance mean, for display.
    sds = {s: c["strength_sd"] for s, c in entries.items()}
    weights = {s: 1.0 / sd**2 for s, sd in sds.items() if sd > 0 and math.isfinite(sd)}
    pooled = sum(w * entries[s]["strength"] for s, w in weights.items()) / sum(weights.values()) \
        if weights else math.nan
    pooled_sd = 1.0 / math.sqrt(sum(weights.values())) if weights else math.inf
    decision = Decision(False, math.nan, None, math.nan, math.nan, (NO_HELDOUT,))
    return CandidateOutcome(
        effect=name, strength=pooled, ci95=interval95(pooled, pooled_sd), screen_score=math.nan,
        screen_strength=math.nan, error=_relative_rms(rows, "model_"), heldout_error=math.nan,
        # Noise known (the features are in units of their assumed sd): one strength per subject.
        delta_aicc=delta_aicc(chi2, base_chi2, 1.0, added_parameters=len(entries)),
        decision=decision,
        extra={"strength_by_subject": {s: c["strength"] for s, c in entries.items()},
               "ci95_by_subject": {s: c["ci95"] for s, c in entries.items()},
               "chi2": chi2, "chi2_drop_in_sample": base_chi2 - chi2},
    )


def _with_effect(outcome: CandidateOutcome, table: dict, added_by_user: bool) -> WithEffect:
    fitted = _subjects(table)
    n_values = 3 * sum(len(e["observed_vs_linear"]) for e in fitted.values())
    chi2 = outcome.extra["chi2"]
    return WithEffect(
        effect=outcome.effect, strength=outcome.strength, ci95=outcome.ci95, error=outcome.error,
        chi2_per_dof=chi2 / max(n_values - 4 * len(fitted), 1), rss_m2=math.nan,
        heldout_error=math.nan, heldout_chi2_per_dof=math.nan,
        parameters=outcome.extra["strength_by_subject"], accepted=False,
        added_by_user=added_by_user, localise={},
        extra={"ci95_by_subject": outcome.extra["ci95_by_subject"]})


def run_table(path: str | Path, add: str | None = None, progress: bool = True) -> dict:
    """The report dict of a summary-table diagnosis (module docstring)."""
    path = Path(path)
    candidates = diagnosis_candidates("human")
    names = list(candidates) + ([add] if add is not None and add not in candidates else [])
    table = diagnose_table(path, candidates=names, progress=progress)
    baseline = _baseline(table)
    base_chi2 = sum(e["linear_chi2"] for e in _subjects(table).values())
    outcomes = {n: _outcome(n, table, base_chi2) for n in names}
    ranking = rank(list(outcomes.values()), candidates)
    missing, chosen = choose(ranking, candidates, add)
    with_effect = None if chosen is None else _with_effect(outcomes[chosen], table, add is not None)
    return assemble_report("human", baseline, ranking, missing, with_effect, curves={},
                           family_keys={"measurement_kind": "summary_table",
                                        "observation_sd": table["observation_sd"],
                                        "decision_note": NO_HELDOUT, "table": table})


def _plot(report: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    subjects = {s: e for s, e in report["table"]["subjects"].items() if "observed_vs_linear" in e}
    best = report["ranking"][0]["effect"] if report["ranking"] else None
    fig, axes = plt.subplots(len(subjects) or 1, 3, figsize=(11, 2.8 * max(len(subjects), 1)), squeeze=False)
    for i, (subject, entry) in enumerate(subjects.items()):
        rows = entry["observed_vs_linear"]
        force = [r["force_max_N"] for r in rows]
        cand = next((c for c in entry["candidates"] if c["effect"] == best), None)
        for j, (q, label, unit) in enumerate(QUANTITIES):
            ax = axes[i][j]
            ax.plot(force, [r[q] for r in rows], "o", color="0.2", label="table")
            ax.plot(force, [r["linear_" + q] for r in rows], "-", color="tab:red", label="linear model")
            if cand is not None:
                ax.plot(force, [r["model_" + q] for r in cand["rows"]], "--", color="tab:green",
                        label=f"with {best}")
            ax.set_title(f"{subject}: {label}", fontsize=9)
            ax.set_xlabel("force (N)")
            ax.set_ylabel(unit, fontsize=8)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.suptitle("human summary table: identified quantities against force", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _recording(report: dict, path: Path) -> None:
    from trunklab.datagen.viz.recording import close_recording, open_recording
    from trunklab.datagen.viz.series import entity_name, log_indexed_series

    stream, _ = open_recording("trunklab_diagnosis", path)
    for subject, entry in report["table"]["subjects"].items():
        rows = entry.get("observed_vs_linear", [])
        force = np.array([round(r["force_max_N"]) for r in rows])
        for q, label, unit in QUANTITIES:
            root = f"diagnosis/human_table/{entity_name(subject)}/{entity_name(q)}"
            log_indexed_series(stream, f"{root}/table", "force_N", force, np.array([r[q] for r in rows]),
                               name=f"{subject} {label} table ({unit})")
            log_indexed_series(stream, f"{root}/linear", "force_N", force,
                               np.array([r["linear_" + q] for r in rows]), name=f"{subject} {label} linear model ({unit})")
    close_recording(stream)


def _markdown(report: dict) -> str:
    b = report["baseline"]
    lines = ["# Diagnosis of the human model on a summary table", "",
             f"Rows fitted: {', '.join(b['fit_units'])}. {report['decision_note'].capitalize()}.", "",
             "## Linear model, one parameter set per subject", "",
             f"- error (relative RMS of d0/F, f_d, zeta): {b['error']:.4g}",
             f"- chi^2/dof with the assumed observation sd ({', '.join(f'{k} {v:g}' for k, v in report['observation_sd'].items())}): {b['chi2_per_dof']:.3g}",
             ""]
    for subject, rows in b["rows"].items():
        bad = [f"{r['force_max_N']:g} N ({'; '.join(r['failures'])})" for r in rows if not r["usable"]]
        if bad:
            lines.append(f"- {subject}: rows not fitted, their quantities contradict each other: {', '.join(bad)}")
    lines += ["", "## Candidates, in-sample", "", "| effect | chi^2 drop | dAICc | strength by subject |",
              "|---|---|---|---|"]
    for r in report["ranking"]:
        by = ", ".join(f"{s} {v:.3g} [{lo:.3g}, {hi:.3g}]" for (s, v), (lo, hi)
                       in zip(r["strength_by_subject"].items(), r["ci95_by_subject"].values()))
        lines.append(f"| {r['effect']} | {r['chi2_drop_in_sample']:.3g} | {r['delta_aicc']:.3g} | {by} |")
    lead = report["ranking"][0] if report["ranking"] else None
    lines += ["", "## What it points to", "",
              "No effect is reported: " + report["decision_note"] + "." + (
                  f" The largest in-sample chi^2 drop is {lead['effect']}'s ({lead['chi2_drop_in_sample']:.3g});"
                  " a time-series file of the same subjects (`trunklab diagnose human --measurements SERIES`)"
                  " can decide it on held-out force levels." if lead else ""), ""]
    return "\n".join(lines)


def write_table_report(result: dict, out_dir: str | Path, recording: bool = True) -> dict:
    from trunklab.datagen.diagnosis.report import clean_for_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = clean_for_json(result)
    (out / "report.json").write_text(json.dumps(report, indent=2))
    _plot(report, out / "table_fit.png")
    if recording:
        _recording(report, out / "diagnosis.rrd")
    (out / "report.md").write_text(_markdown(report))
    return report
