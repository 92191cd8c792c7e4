"""report.md's sections on the linear stage and on discovery.

Contract: :func:`linear_stage_markdown(report) -> list[str]` renders report.json's
``linear_stage`` (:mod:`trunklab.datagen.diagnosis.linear_stage`; absent: no lines): every
linear structure tried with its chi^2/dof on the fitting and held-out levels, the one chosen
and why, the superposition test, and the linear element named, if any.
:func:`discovered_markdown(report) -> str` renders ``discovered``
(:mod:`trunklab.datagen.diagnosis.discovery`; absent: ""), the terms no candidate held.
"""

from __future__ import annotations


def _fmt(x, spec=".3g") -> str:
    return "n/a" if x is None else format(x, spec)


def linear_stage_markdown(report: dict) -> list[str]:
    stage = report.get("linear_stage")
    if not stage:
        return []
    sup = stage["superposition"]
    lines = [
        "## Linear stage", "",
        f"Superposition (displacement per newton across levels): chi^2/dof {_fmt(sup['chi2_per_dof'])} "
        + ("- the levels superpose: what is left is linear." if sup["linear"] else
           "- the levels do not superpose: the trunk is nonlinear (linear elements not tried)."), "",
        "| linear baseline | parameters | chi^2/dof | held-out chi^2/dof | held-out error |",
        "|---|---|---|---|---|",
    ]
    for t in stage["tried"]:
        mark = " **(chosen)**" if t["name"] == stage["chosen"] else ""
        lines.append(f"| {t['label']}{mark} | {t['n_parameters']} | {_fmt(t['chi2_per_dof'])} | "
                     f"{_fmt(t['heldout_chi2_per_dof'])} | {_fmt(t['heldout_error'], '.4g')} |")
    lines += ["", f"Baseline: {stage['chosen_label']}. {stage['reason'].capitalize()}."]
    for search in stage.get("searches", []):
        found = ", ".join(search["missing_effects"]) or "nothing"
        lines.append(f"- search on `{search['baseline']}`: found {found}; held-out chi^2/dof of its "
                     f"last model {_fmt(search['final_heldout_chi2_per_dof'])}")
    element = stage["linear_elements"].get(stage["chosen"])
    if element is not None:
        shape = next(k for k in ("time_constant_s", "latency_s") if k in element)
        lines += ["", f"Linear element named: **{element['effect']}**, strength {_fmt(element['strength'], '.4g')} "
                  f"(95 % [{_fmt(element['ci95'][0], '.3g')}, {_fmt(element['ci95'][1], '.3g')}]), "
                  f"{shape} {_fmt(element[shape], '.3g')}; held-out error {_fmt(element['heldout_error_before'], '.4g')}"
                  f" -> {_fmt(element['heldout_error'], '.4g')}."]
    approx = stage.get("approximation") or {}
    if approx.get("modes"):
        lines += ["", "Fitted approximation's modes: " + "; ".join(
            f"{m['frequency_hz']:.3g} Hz, damping {m['damping_ratio']:.3g}, static compliance "
            f"{m['static_compliance_mm_per_N']:.3g} mm/N" for m in approx["modes"]) + "."]
    return lines + [""]


def discovered_markdown(report: dict) -> str:
    if "discovered" not in report:
        return ""
    found = report["discovered"]
    lines = ["", "## Discovered: what no candidate holds", ""]
    if found is None:
        lines.append("Sparse regression of the last model's misfit over physical force terms at T8 "
                     "found no term that lowers the held-out chi^2 by 25 (discovered: null).")
        return "\n".join(lines) + "\n"
    lines += ["| term | kind | coefficient | 95 % interval | time constant s |", "|---|---|---|---|---|"]
    for t in found["terms"]:
        lines.append(f"| `{t['term']}` | {t['kind']} | {_fmt(t['coefficient'], '.4g')} {t.get('units', '')} | "
                     f"[{_fmt(t['ci95'][0], '.3g')}, {_fmt(t['ci95'][1], '.3g')}] | {_fmt(t.get('time_constant_s'))} |")
    lines += ["", f"Held-out error {_fmt(found['heldout_error_before'], '.4g')} -> {_fmt(found['heldout_error'], '.4g')}"
              f" ({_fmt(found['heldout_excess_explained'], '.2f')} of the misfit beyond noise explained)."]
    accepted = found.get("accepted_effects") or []
    if accepted:
        lines += ["", "Found on the model with " + ", ".join(
            f"{a['effect']} (refitted beside the terms to {_fmt(a['strength'], '.4g')})" for a in accepted) + "."]
    if found.get("effect_file"):
        name = found["effect_file"]
        lines += ["", f"`{name}` is the whole missing force as a plug-in effect (the terms, with the states "
                  "of memory, delay and loops, and the accepted effects): edit it and refit it with "
                  f"`trunklab diagnose human --effects {name} --add discovered_effect`."]
    return "\n".join(lines) + "\n"
