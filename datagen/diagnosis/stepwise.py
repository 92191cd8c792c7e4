"""Several missing effects, one after another: the human diagnosis run stepwise.

Contract: :func:`stepwise(report, adapter, run, max_steps)` takes the first diagnosis's
report and its adapter. While the last step found a missing effect (at most ``max_steps``,
:data:`MAX_STEPS` by default), it puts that effect into the model at its fitted strength
(:meth:`~trunklab.datagen.diagnosis.human_model.HumanDiagnosisModel.with_accepted`) and runs
the whole diagnosis again (``run(adapter) -> report``): the baseline parameters are refitted
with the accepted effects in, and every remaining candidate is screened, refitted and judged
on the held-out levels against that baseline by the same rule. It adds to the first report
``missing_effects`` (the accepted effects in order, each with its strength, interval, and the
errors before and after it, so the held-out error falls step by step) and ``steps`` (one
entry per diagnosis run, the last the one that accepted nothing). ``missing_effect`` is the
first of ``missing_effects``.

Two effects of similar size: neither alone removes half of the held-out misfit beyond noise,
so the rule rejects both at the first step. The first step therefore also takes, on
probation, the leading candidate that passes every other part of the rule (a held-out chi^2
drop of at least 25, a physical strength, an interval excluding 0). The effects accepted
after it are judged by the whole rule against the model with it, and the set is kept only
if together they pass the whole rule against the first baseline
(:func:`~trunklab.datagen.diagnosis.decide.decide` on the first and last held-out misfits);
otherwise nothing is reported. Where the first step accepted its effect outright, the report's
``with_effect`` is that step's; on probation it is the next step's baseline (the model with
the effect in, its parameters refitted).

An accepted effect's strength joins the baseline parameters of every later step, so each
step refits the earlier strengths with its own (an earlier effect does not keep what it
absorbed of a later one while it was alone: softening and friction planted together, the
softening alone came out 0.41 for 0.30 planted, and a third, spurious effect then passed
against the model with it fixed). ``strength`` and ``ci95`` of each entry are the last
model's joint fit (its baseline's Wald interval), ``strength_alone`` and ``ci95_alone`` the
step's own; the last model's held-out error is ``heldout_error_joint`` of the report's
``steps``.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.decide import MIN_HELDOUT_CHI2_DROP, decide, estimate_reasons
from trunklab.datagen.effects import make_effect

MAX_STEPS = 3


def step_entry(report: dict, effect: str, accepted_before: list, on_probation: bool) -> dict:
    row = next(r for r in report["ranking"] if r["effect"] == effect)
    return {"effect": effect, "strength": row["strength"], "ci95": list(row["ci95"]),
            "error": row["error"], "heldout_error": row["heldout_error"],
            "error_before": report["baseline"]["error"],
            "heldout_error_before": report["baseline"]["heldout_error"],
            "heldout_chi2_drop": row["heldout_chi2_drop"], "accepted_before": accepted_before,
            "on_probation": on_probation}


def _on_probation(report: dict) -> str | None:
    """The leading candidate that fails only the share of the misfit it explains."""
    for row in report["ranking"]:
        allowed = type(make_effect(row["effect"], 0.0)).allowed
        if (row["heldout_chi2_drop"] is not None and row["heldout_chi2_drop"] >= MIN_HELDOUT_CHI2_DROP
                and not estimate_reasons(row["strength"], row["ci95"], allowed)):
            return row["effect"]
    return None


def _jointly_material(report: dict, adapter, last: dict, final_heldout_error: float) -> bool:
    """The whole rule on the set: the first baseline's held-out misfit against the last model's."""
    _, held = adapter.split()
    data = adapter.data(held)
    scale = float(data @ data)
    rss_first = report["baseline"]["heldout_error"] ** 2 * scale
    rss_last = final_heldout_error**2 * scale
    allowed = type(make_effect(last["effect"], 0.0)).allowed
    return decide(rss_first, rss_last, data.size, adapter.sigma, last["strength"],
                  tuple(last["ci95"]), allowed).accepted


def stepwise(report: dict, adapter, run, max_steps: int = MAX_STEPS) -> dict:
    accepted, steps, stage, current, after_first = [], [], report, adapter, None
    stage_on_current = True  # the last diagnosis ran on the model with every accepted effect
    while True:
        effect, probation = stage["missing_effect"], False
        if effect is None and stage is report and max_steps > 1:
            effect, probation = _on_probation(stage), True
        steps.append({"accepted_before": [a["effect"] for a in accepted],
                      "baseline_heldout_error": stage["baseline"]["heldout_error"],
                      "missing_effect": effect, "on_probation": probation and effect is not None})
        if effect is None:
            break
        accepted.append(step_entry(stage, effect, [a["effect"] for a in accepted], probation))
        w = stage["with_effect"]
        base_x = [w["parameters"][n] for n in current.base_names] if w is not None and w["effect"] == effect else None
        current = current.with_accepted(effect, accepted[-1]["strength"], base_x)
        stage_on_current = False
        if not current.candidates or len(accepted) >= max_steps:
            break  # nothing left to try, or as many effects as asked for
        stage = run(current)
        stage_on_current = True
        after_first = stage if after_first is None else after_first
    if len(accepted) >= 2:
        _joint(accepted, stage, steps)
    if accepted and accepted[0]["on_probation"]:
        final = steps[-1].get("heldout_error_joint", accepted[-1]["heldout_error"])
        if len(accepted) < 2 or not _jointly_material(report, adapter, accepted[-1], final):
            accepted = []  # the probation failed: the set does not pass the rule as a whole
        else:
            _promote(report, accepted[0], after_first)
    report["missing_effects"] = accepted
    report["steps"] = steps
    report["_final_model"] = _final_model(current, stage, stage_on_current, bool(accepted), report)
    return report


def _final_model(current, stage: dict, on_current: bool, any_accepted: bool, first: dict):
    """(adapter, parameters) of the last model: every accepted effect in it (none where the
    probation failed and nothing was kept), for what follows the search (discovery)."""
    if not any_accepted:
        if current.accepted:
            # A probation that failed: back to the model without its effect, with the first
            # diagnosis's baseline parameters (fitted without it; the probation's stage holds
            # parameters refitted with the effect in).
            stage, on_current = first, True
        while current.accepted:
            current = _without_last(current)
    source = stage["baseline"]["parameters"] if on_current else (stage.get("with_effect") or {}).get("parameters", {})
    x = np.array([float(source.get(n, x0)) for n, x0 in zip(current.base_names, current.base_x0)])
    return current, x


def _without_last(adapter):
    import copy

    out = copy.copy(adapter)
    out.accepted = adapter.accepted[:-1]
    out.base_x0 = adapter.base_x0[:-1]
    return out


def _joint(accepted: list[dict], last: dict, steps: list[dict]) -> None:
    """Each accepted strength as the last model fitted it with all the others (module
    docstring); where the search stopped at its step limit, the last step's own fit."""
    baseline = last["baseline"]
    names = [a["effect"] for a in accepted]
    if all(n in baseline["parameters"] for n in names):
        values, intervals = baseline["parameters"], baseline["ci95"]
        steps[-1]["heldout_error_joint"] = baseline["heldout_error"]
    else:
        w = last.get("with_effect") or {}
        values, intervals = w.get("parameters", {}), {}
        steps[-1]["heldout_error_joint"] = accepted[-1]["heldout_error"]
    for entry in accepted:
        entry["strength_alone"], entry["ci95_alone"] = entry["strength"], entry["ci95"]
        if entry["effect"] in values:
            entry["strength"] = float(values[entry["effect"]])
            entry["ci95"] = list(intervals.get(entry["effect"], entry["ci95"]))


def _promote(report: dict, first: dict, after_first: dict) -> None:
    """The first step's report, with the effect taken on probation reported: its with_effect
    is the next step's baseline (the model with the effect in)."""
    b = after_first["baseline"]
    report["missing_effect"] = first["effect"]
    if report["with_effect"] is not None and report["with_effect"].get("added_by_user"):
        return  # the user's --add effect keeps the with_effect entry
    report["with_effect"] = {
        "effect": first["effect"], "strength": first["strength"], "ci95": first["ci95"],
        "error": b["error"], "chi2_per_dof": b["chi2_per_dof"], "rss_m2": b["rss_m2"],
        "heldout_error": b["heldout_error"], "heldout_chi2_per_dof": b["heldout_chi2_per_dof"],
        "parameters": {**b["parameters"], first["effect"]: first["strength"]}, "accepted": True,
        "added_by_user": False, "localise": b["localise"], "aicc": b.get("aicc"),
    }
    report["_curves"]["with_effect"] = after_first["_curves"]["baseline"]
