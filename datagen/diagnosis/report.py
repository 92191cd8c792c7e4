"""Writing a diagnosis: DIR/report.json (docs/diagnosis.md contract), DIR/report.md, PNGs, a .rrd.

``write_report(result, out_dir)`` takes the dict of
:func:`trunklab.datagen.diagnosis.core.run_diagnosis` (human or elephant) and writes the four
artefacts; the recording goes through the viz package's
``log_diagnosis`` (a leaf: only this writer imports it, and only when it is called).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from trunklab.datagen.diagnosis.decide import MIN_HELDOUT_CHI2_DROP
from trunklab.datagen.diagnosis.linear_report import discovered_markdown, linear_stage_markdown
from trunklab.datagen.diagnosis.metrics import linear_trend
from trunklab.datagen.diagnosis.plots import plot_residual_map, plot_signals


def clean_for_json(value, keep_nonfinite: bool = False):
    """JSON-safe: numpy scalars to floats, non-finite floats to null (or kept, for text that
    formats them as "nan" and "inf" instead of failing on a null)."""
    if isinstance(value, dict):
        return {k: clean_for_json(v, keep_nonfinite) for k, v in value.items() if not k.startswith("_")}
    if isinstance(value, (list, tuple)):
        return [clean_for_json(v, keep_nonfinite) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if keep_nonfinite or math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def print_scorecard(figures: dict, json_path: str | None) -> int:
    """A scorecard's summary (every figure but the cases) on stdout; all of it in ``json_path``."""
    print(json.dumps({k: v for k, v in figures.items() if k != "cases"}, indent=2))
    if json_path:
        Path(json_path).write_text(json.dumps(figures, indent=2))
    return 0


def write_report(result: dict, out_dir: str | Path, recording: bool = True) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if result.get("discovered"):
        from trunklab.datagen.diagnosis.discovery import write_discovered_effect

        write_discovered_effect(result["discovered"], out / "discovered_effect.py")
    report = clean_for_json(result)
    (out / "report.json").write_text(json.dumps(report, indent=2))
    curves = result["_curves"]
    model = result["model"]
    plot_signals(curves, out / "signals.png", f"{model}: measured vs model")
    plot_residual_map(curves, out / "residual_map.png", f"{model}: where the baseline misses")
    if recording:
        _write_recording(result, out / "diagnosis.rrd")
    shown = clean_for_json(result, keep_nonfinite=True)  # a non-finite figure reads "nan", not a crash
    markdown = render_markdown(shown)
    if report.get("missing_effects"):
        plot_error_steps(report, out / "error_steps.png")
        markdown += steps_markdown(shown)
    markdown += discovered_markdown(shown)
    markdown += warnings_markdown(report)
    (out / "report.md").write_text(markdown)
    return report


def warnings_markdown(report: dict) -> str:
    """The loader's and the fit's warnings (implausible data, parameters at a bound), so that
    the report a reader opens says what the command line said."""
    warnings = report.get("warnings") or []
    if not warnings:
        return ""
    return "\n## Warnings\n\n" + "".join(f"- {w}\n" for w in warnings)


def _error_steps(report: dict) -> list[tuple[str, float]]:
    """(label, held-out error) of the baseline, after each accepted effect, and after the
    joint refit where there is one: the falling curve of a stepwise diagnosis."""
    steps = report["missing_effects"]
    points = [("baseline", steps[0]["heldout_error_before"])]
    points += [(f"+ {m['effect']}", m["heldout_error"]) for m in steps]
    joint = report.get("steps", [{}])[-1].get("heldout_error_joint")
    if joint is not None:
        points.append(("joint refit", joint))
    return points


def steps_markdown(report: dict) -> str:
    lines = ["", "## Missing effects, step by step", "",
             "| step | effect | strength | 95 % interval | held-out error before | after |", "|---|---|---|---|---|---|"]
    for k, m in enumerate(report["missing_effects"], 1):
        lines.append(f"| {k} | {m['effect']}{' (on probation)' if m.get('on_probation') else ''} | "
                     f"{_fmt(m['strength'])} | [{_fmt(m['ci95'][0])}, {_fmt(m['ci95'][1])}] | "
                     f"{_fmt(m['heldout_error_before'])} | {_fmt(m['heldout_error'])} |")
    points = _error_steps(report)
    lines += ["", "Held-out error: " + " -> ".join(f"{label} {_fmt(e)}" for label, e in points)
              + " (error_steps.png).", ""]
    return "\n".join(lines)


def plot_error_steps(report: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = _error_steps(report)
    fig, ax = plt.subplots(figsize=(5.5, 3.0))
    ax.plot(range(len(points)), [e for _, e in points], "o-", color="tab:green")
    ax.set_xticks(range(len(points)), [label for label, _ in points], fontsize=8)
    ax.set_ylabel("held-out error (relative RMS)", fontsize=8)
    ax.set_title(f"{report['model']}: the held-out error after each accepted effect", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _per_unit_error(curves: list[dict]) -> np.ndarray:
    return np.array([
        np.linalg.norm(np.asarray(c["measured"]) - np.asarray(c["model"]))
        / max(np.linalg.norm(c["measured"]), 1e-300) for c in curves
    ])


def _write_recording(result: dict, path: Path) -> None:
    from trunklab.datagen.viz.diagnosis import log_diagnosis

    curves = result["_curves"]
    before, after = curves["baseline"], curves.get("with_effect")
    n_t = min(len(c["t_s"]) for c in before)
    stack = lambda cs: np.column_stack([np.asarray(c["model"])[:n_t] for c in cs])  # noqa: E731
    scale = before[0].get("plot_scale", 1.0)
    with_effect = result["with_effect"]
    log_diagnosis(
        path, model=result["model"], t_s=np.asarray(before[0]["t_s"])[:n_t],
        measured=np.column_stack([np.asarray(c["measured"])[:n_t] for c in before]) * scale,
        before=stack(before) * scale,
        after=None if after is None else stack(after) * scale,
        segment_labels=[c["label"] for c in before],
        residual_before=_per_unit_error(before),
        residual_after=None if after is None else _per_unit_error(after),
        error_before=result["baseline"]["error"],
        error_after=None if with_effect is None else with_effect["error"],
        effect=None if with_effect is None else with_effect["effect"],
        ranking=[(r["effect"], r["score"]) for r in result["ranking"]],
        channel_names=[c["label"] for c in before],
        units=before[0].get("plot_unit", ""),
        error_steps=_error_steps(result) if result.get("missing_effects") else (),
    )


def format_figure(x, spec=".4g"):
    """A figure for text; "n/a" where the report has none (null in report.json)."""
    return "n/a" if x is None else format(x, spec)


_fmt = format_figure


def _elephant_localise_lines(fit: dict, held: dict) -> list[str]:
    lines = ["| trial | class | relative RMS | RMS (mm) | tip RMS (mm) | chi^2 per sample |",
             "|---|---|---|---|---|---|"]
    for p in fit["per_trial"] + [dict(q, trial=q["trial"] + " (held out)") for q in held.get("per_trial", [])]:
        lines.append(f"| {p['trial']} | {p['movement_class']} | {p['relative_rms']:.5f} | {p['rms_mm']:.2f} "
                     f"| {p['tip_rms_mm']:.2f} | {p['chi2_per_sample']:.2f} |")
    trend = fit["section_trend"]
    lines += [
        "",
        "- residual RMS by section, base to tip (mm): "
        + ", ".join(f"{v:.2f}" for v in fit["residual_rms_by_section_mm"]),
        f"- trend along the trunk: slope {trend['slope']:.3g} mm per section, t = {trend['t']:.2f} "
        "(|t| > 3: the misfit grows towards one end, where the model is too stiff or too soft)",
        "- residual RMS by eighth of the record (mm): "
        + ", ".join(f"{w:.2f}" for w in fit["residual_rms_by_time_window_mm"]),
        f"- worst section: {fit['worst_section']}; worst trial: {fit['worst_trial']}",
    ]
    return lines


def _localise_lines(fit: dict, held: dict) -> list[str]:
    if "per_trial" in fit:
        return _elephant_localise_lines(fit, held)
    levels = fit.get("per_force_level", []) + held.get("per_force_level", [])
    if not levels:
        return ["```", json.dumps(fit, indent=1)[:3000], "```"]
    lines = ["| force level | relative RMS | chi^2 per sample | gain error (+: softer than model) | peak measured / model (mm) |",
             "|---|---|---|---|---|"]
    for p in sorted(levels, key=lambda p: p["force_max_N"]):
        lines.append(f"| {p['force_max_N']:g} N | {p['relative_rms']:.4f} | {p['chi2_per_sample']:.2f} "
                     f"| {p['gain_error']:+.4f} | {p['peak_measured_mm']:.2f} / {p['peak_model_mm']:.2f} |")
    # Descriptive only (not used by the decision): the trend over every level, fitted and
    # held out, since two fitted levels alone cannot show one.
    trend = linear_trend(np.array([p["force_max_N"] for p in levels]),
                         np.array([p["gain_error"] for p in levels]))
    windows = fit.get("residual_rms_by_time_window_mm", [])
    lines += [
        "",
        f"- trend of the gain error with force (all {trend['n']} levels): slope {trend['slope']:.3g} per N, "
        f"t = {trend['t']:.2f} (|t| > 3: the response per newton changes with amplitude, "
        "so superposition fails; needs 3 levels or more)",
        "- residual RMS by eighth of the record (mm): " + ", ".join(f"{w:.3f}" for w in windows),
        f"- worst force level: {fit.get('worst_force_level_N', 'n/a')} N; worst time window: "
        f"{fit.get('worst_time_window', 'n/a')} (0 = start)",
    ]
    return lines


def _detection_lines(ranking: list[dict]) -> list[str]:
    """What the held-out data could show of the leading candidate, where nothing was reported
    (decide.heldout_information): the strength it would need, and the drop to expect."""
    lead = next((r for r in ranking if r.get("detectable_strength") is not None), None)
    if lead is None:
        return []
    cv = ", with every trial held out once" if "crossvalidated" in lead else ""
    return ["", f"What these data can show: the leading candidate `{lead['effect']}`, fitted at "
            f"{_fmt(lead['strength'])}, would need a strength of about "
            f"{_fmt(lead['detectable_strength'], '.3g')} for its held-out chi^2 drop to reach the "
            f"rule's {MIN_HELDOUT_CHI2_DROP:g} on average{cv}. At the fitted strength the drop to expect "
            f"was {_fmt(lead['expected_heldout_chi2_drop'], '.1f')} +- "
            f"{_fmt(lead['expected_heldout_chi2_drop_sd'], '.1f')}; measured "
            f"{_fmt(lead['heldout_chi2_drop'], '.1f')}. A real effect weaker than that needs "
            "more (or longer) held-out data to be reported."]


def render_markdown(report: dict) -> str:
    b, w = report["baseline"], report["with_effect"]
    lines = [
        f"# Diagnosis of the {report['model']} model", "",
        f"Fitting units: {', '.join(b['fit_units'])}; held out: {', '.join(b['heldout_units'])}.",
        f"Noise estimated from the data: {_fmt(b['noise_sd'], '.3g')} (SI).", "",
        *([f"Force model: {report['force_model']}.", ""] if report.get("force_model") else []),
        *([report["baseline_reference"]["note"], ""] if report.get("baseline_reference") else []),
        *linear_stage_markdown(report),
        "## Baseline", "",
        f"- error (relative RMS, fitting units): {_fmt(b['error'])}",
        f"- held-out error: {_fmt(b['heldout_error'])}",
        f"- chi^2/dof: {_fmt(b['chi2_per_dof'], '.3g')} (1 means the misfit is noise)",
        "- parameters: " + ", ".join(f"{k} = {v:.4g}" for k, v in b["parameters"].items()),
        "", "### Where the baseline fails", "",
        *_localise_lines(b.get("localise", {}), b.get("localise_heldout", {})), "",
        "## Candidate effects (best first)", "",
        "| effect | score (held-out error reduction) | screen nR^2 | strength | 95% CI | held-out error | held-out excess explained | dAICc | accepted |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report["ranking"]:
        lines.append(
            f"| {r['effect']}{' (refit stopped behind the leader)' if r.get('refit_stopped_behind') else ''} "
            f"| {_fmt(r['score'], '.3f')} | {_fmt(r['screen_score_nR2'], '.3g')} "
            f"| {_fmt(r['strength'])} | [{_fmt(r['ci95'][0], '.3g')}, {_fmt(r['ci95'][1], '.3g')}] "
            f"| {_fmt(r['heldout_error'])} | {_fmt(r.get('heldout_excess_explained'), '.2f')} "
            f"| {_fmt(r['delta_aicc'], '.1f')} | "
            f"{'yes' if r['accepted'] else 'no: ' + '; '.join(r['rejected_because'])} |"
        )
    lines += ["", "## Decision", ""]
    cv = report.get("crossvalidation")
    if cv:
        lines += [
            f"`{cv['effect']}`, the leading candidate, was judged with every trial held out once "
            f"({len(cv['folds'])} folds; strength per fold: "
            + ", ".join(_fmt(f["strength"]) for f in cv["folds"]) + "):",
            f"- held-out error {_fmt(cv['heldout_error_baseline'])} -> {_fmt(cv['heldout_error_with_effect'])}, "
            f"chi^2 drop {_fmt(cv['heldout_chi2_drop'], '.1f')} over {cv['n_values']} values, "
            + (f"excess explained {_fmt(cv['heldout_excess_explained'], '.2f')}: "
               if cv["heldout_excess_explained"] is not None else "no held-out misfit beyond noise: ")
            + ("accepted" if cv["accepted"] else "rejected (" + "; ".join(cv["rejected_because"]) + ")"), ""]
    if report["missing_effect"]:
        lines.append(f"Missing effect: **{report['missing_effect']}**.")
    else:
        lines.append("No candidate explains the misfit on held-out data (missing_effect: null).")
        lines += _detection_lines(report["ranking"])
    if w is not None:
        lines += [
            "", f"With `{w['effect']}` at strength {_fmt(w['strength'])} "
            f"(95% CI [{_fmt(w['ci95'][0], '.3g')}, {_fmt(w['ci95'][1], '.3g')}])"
            + (" (added by the user)" if w.get("added_by_user") else "") + ":",
            f"- error {_fmt(b['error'])} -> {_fmt(w['error'])}",
            f"- held-out error {_fmt(b['heldout_error'])} -> {_fmt(w['heldout_error'])}",
        ]
    lines += ["", "![measured vs model](signals.png)", "", "![residual map](residual_map.png)", "",
              "The Rerun recording of the same is `diagnosis.rrd`."]
    return "\n".join(lines) + "\n"
