"""The linear stage of the human diagnosis: the best linear baseline before any nonlinear effect.

Contract: :func:`linear_stage(adapter) -> (adapter, summary)` fits, on the fitting force
levels, the calibrated FE trunk's three parameters and then best linear approximations of
one, two and three modes (:class:`~trunklab.datagen.diagnosis.linear_approximation.ModalApproximation`,
each order started from the last one's fit with a mode added at several frequencies). It
returns the adapter whose linear T8 dynamics every nonlinear candidate is then judged
against, and the summary that report.json keeps under ``linear_stage``.

Why: a measured trunk is not our FE. On linear data from a foreign structure the FE's three
parameters leave a misfit hundreds of times the noise (its higher modes and quasi-static
correction answer at T8 before the measured trunk does), and that misfit is then what every
nonlinear candidate is asked to explain, so none passes and the one that absorbs the linear
mismatch best ranks first. The rule, each figure with the noise known (chi^2 = RSS / sigma^2):

1. Among the approximations, a mode more is kept only if it lowers AIC = chi^2 + 2 k on the
   fitting levels by more than :data:`MIN_AIC_GAIN` and by at least :data:`MIN_EXCESS_SHARE`
   of the misfit beyond noise (chi^2 - n) left by one mode less. Why the share: where the
   misfit is nonlinear (amplitude-dependent), every added mode absorbs a sliver of it, and
   with 10^4 values a sliver is worth far more than 10 in AIC; a mode the data call for
   removes a large part of what is left.
2. The chosen approximation replaces the FE only if it lowers AIC by more than
   :data:`MIN_AIC_GAIN` and the held-out levels' chi^2 by at least
   :data:`~trunklab.datagen.diagnosis.decide.MIN_HELDOUT_CHI2_DROP` (the held-out rule's drop):
   flexibility that fits the fitting levels but not the levels between them is no better
   linear trunk. Otherwise the FE stays, and with it its physical parameters.

Where an approximation replaces the FE, the nonlinear search (:mod:`~trunklab.datagen.diagnosis.stepwise`)
runs on both linear baselines and :func:`choose_chain` keeps the approximation's only if its
last model predicts the held-out levels better by that same drop. Why both: on strongly
nonlinear data a flexible linear approximation also absorbs part of the amplitude effect on
the fitting levels, and a baseline that has done so can hide the very effect (an FE trunk
with softening and friction planted together: the two-mode approximation's held-out chi^2
was half the FE's, and neither effect passed against it, while the FE's search found both).

The summary also holds a superposition test on the data alone (:func:`superposition`): each
level's displacement per newton against the mean of all levels. A linear trunk's responses
per newton coincide; what is left beyond noise is what no linear baseline can fit.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.decide import MIN_HELDOUT_CHI2_DROP
from trunklab.datagen.diagnosis.fitting import FitProblem, evaluate, fit
from trunklab.datagen.diagnosis.linear_approximation import ModalApproximation
from trunklab.datagen.diagnosis.linear_elements import ELEMENTS, WithLinearElement
from trunklab.datagen.diagnosis.metrics import relative_rms

MIN_AIC_GAIN = 10.0
MIN_EXCESS_SHARE = 0.1
MAX_MODES = 3
# Where a new mode is started, in multiples of the first mode's frequency.
NEW_MODE_MULTIPLES = (2.5, 6.0, 15.0)


def _problem(adapter, units, structure_adapter, x0) -> FitProblem:
    a = structure_adapter
    predict = lambda X: a.predict(units, X, None, np.zeros(len(X)))  # noqa: E731
    return FitProblem(a.base_names, np.asarray(x0, float), a.base_lower, a.base_upper, a.base_step,
                      predict, adapter.data(units), adapter.sigma)


def _figures(adapter, candidate, result, label: str, name: str) -> dict:
    fit_units, held = adapter.split()
    held_result = evaluate(_problem(adapter, held, candidate, result.x), result.x)
    sigma2 = adapter.sigma**2
    chi2 = result.rss / sigma2
    return {
        "name": name, "label": label, "n_parameters": int(result.x.size),
        "chi2_per_dof": chi2 / max(result.n - result.k, 1),
        "heldout_chi2_per_dof": held_result.rss / sigma2 / max(held_result.n, 1),
        "error": relative_rms(result.residual, adapter.data(fit_units)),
        "heldout_error": relative_rms(held_result.residual, adapter.data(held)),
        "aic": chi2 + 2.0 * result.k, "heldout_chi2": held_result.rss / sigma2,
        "excess_chi2": chi2 - result.n,
    }


def static_compliance(adapter, units) -> float:
    """Least-squares gain from the (low-passed) force to the displacement, m/N."""
    force = np.concatenate([adapter.forces[i, : adapter.trials[i].n_samples] for i in units])
    data = adapter.data(units)
    return float(max(data @ force / max(force @ force, 1e-300), 1e-9))


def _first_mode_starts(adapter, fe_x, scale: float) -> list[np.ndarray]:
    """One-mode starts from the fitted FE's dominant mode, at three damping ratios."""
    row = adapter.structure.rows(fe_x)
    read = row.phi if row.output is None else row.output
    share = row.phi * read / row.omega**2
    i = int(np.argmax(share))
    compliance = (1.0 / row.static_stiffness) / scale
    f = float(row.omega[i] / (2 * np.pi))
    z = float(row.zeta[i])
    return [np.array([0.95 * compliance, f, zeta, 0.0, 0.05 * compliance]) for zeta in (z, 0.5 * z, 2.0 * z)]


def _best_fit(adapter, fit_units, structure, starts):
    candidate = adapter.with_structure(structure, starts[0])
    best = None
    for x0 in starts:
        result = fit(_problem(adapter, fit_units, candidate, x0), max_nfev=60)
        if best is None or result.rss < best.rss:
            best = result
    return candidate.with_structure(structure, best.x), best


def _final_heldout_rss(report: dict, data_scale: float) -> float:
    """Held-out RSS of the last model of a stepwise report (its baseline if none accepted)."""
    if report.get("missing_effects"):
        last = report["steps"][-1].get("heldout_error_joint", report["missing_effects"][-1]["heldout_error"])
    else:
        last = report["baseline"]["heldout_error"]
    return float(last) ** 2 * data_scale


def choose_chain(reports: list[dict], summary: dict, fe_adapter) -> dict:
    """The FE's report, or the approximation's where its last model predicts the held-out
    levels better by at least the held-out rule's chi^2 drop; ``summary`` records both."""
    _, held = fe_adapter.split()
    data = fe_adapter.data(held)
    scale = float(data @ data)
    chi2 = [_final_heldout_rss(r, scale) / fe_adapter.sigma**2 for r in reports]
    pick = 1 if len(reports) == 2 and chi2[1] <= chi2[0] - MIN_HELDOUT_CHI2_DROP else 0
    summary["searches"] = [{"baseline": name,
                            "missing_effects": [m["effect"] for m in r.get("missing_effects", [])],
                            "final_heldout_chi2_per_dof": c / max(data.size, 1)}
                           for r, c, name in zip(reports, chi2, (summary["fe_name"], summary["approximation_name"]))]
    summary["chosen"] = summary["searches"][pick]["baseline"]
    summary["chosen_label"] = summary["fe_label"] if pick == 0 else summary["approximation_label"]
    element = summary["linear_elements"].get(summary["chosen"])
    if element is not None:  # the linear stage's physical element is the first missing effect
        _name_linear_element(reports[pick], element)
    if len(reports) == 2 and pick == 0:
        summary["reason"] = ("a linear approximation fits the linear baseline better, but the search "
                             "on the FE's predicts the held-out levels at least as well in the end: "
                             "the FE is the baseline")
    return reports[pick]


def _name_linear_element(report: dict, element: dict) -> None:
    report["missing_effects"] = [element] + [
        {**m, "accepted_before": [element["effect"]] + m["accepted_before"]} for m in report.get("missing_effects", [])]
    report["missing_effect"] = element["effect"]
    if report.get("with_effect") is None:
        report["with_effect"] = {
            "effect": element["effect"], "strength": element["strength"], "ci95": element["ci95"],
            "error": element["error"], "chi2_per_dof": report["baseline"]["chi2_per_dof"],
            "rss_m2": report["baseline"]["rss_m2"], "heldout_error": element["heldout_error"],
            "heldout_chi2_per_dof": report["baseline"]["heldout_chi2_per_dof"],
            "parameters": report["baseline"]["parameters"], "accepted": True, "added_by_user": False,
            "localise": report["baseline"]["localise"], "aicc": report["baseline"].get("aicc"),
            "stage": "linear"}


def _mode_kept(fewer: dict, more: dict) -> bool:
    gain = fewer["aic"] - more["aic"]
    return gain > MIN_AIC_GAIN and gain >= MIN_EXCESS_SHARE * max(fewer["excess_chi2"], 0.0)


def superposition(adapter) -> dict:
    """Displacement per newton of every level against the levels' mean, chi^2 per value.

    Each level's record is divided by its peak force; the mean is weighted by the noise of
    each scaled record (sigma / peak force). Levels cut to the shortest record.
    """
    trials = adapter.trials
    n = min(t.n_samples for t in trials)
    peaks = np.array([max(abs(t.force_max_N), 1e-9) for t in trials])
    per_newton = np.stack([t.displacement_m[:n] for t in trials]) / peaks[:, None]
    weights = peaks**2 / adapter.sigma**2
    mean = weights @ per_newton / weights.sum()
    chi2 = float(np.sum(weights[:, None] * (per_newton - mean) ** 2))
    dof = max((len(trials) - 1) * n, 1)
    spread = [float(relative_rms(per_newton[k] - mean, mean)) for k in range(len(trials))]
    return {"chi2_per_dof": chi2 / dof, "relative_spread_by_level": spread,
            "levels_N": [float(p) for p in peaks], "linear": bool(chi2 / dof < 2.0)}


def _element_fits(adapter, fit_units, base, base_x, base_name: str) -> list[tuple]:
    """Each element of :data:`~trunklab.datagen.diagnosis.linear_elements.ELEMENTS` on the
    fitted structure ``base``: (adapter, fit, figures, structure) of its best start."""
    out = []
    for element, spec in ELEMENTS.items():
        structure = WithLinearElement(base, element)
        starts = [structure.start(base_x, parameter=g) for g in spec.grid]
        candidate, result = _best_fit(adapter, fit_units, structure, starts)
        figures = _figures(adapter, candidate, result, structure.label(), f"{base_name}+{element}")
        out.append((candidate, result, figures, structure))
    return out


def _better(fewer: dict, more: dict) -> bool:
    """``more`` (more parameters) is kept over ``fewer``: materially lower AIC (module
    docstring, rule 1) and no worse on the held-out levels."""
    return _mode_kept(fewer, more) and more["heldout_chi2"] <= fewer["heldout_chi2"]


def _best_of(options: list[tuple]) -> tuple:
    """The option (adapter, fit, figures, structure) the rule keeps: the plain structure
    (first) unless an element is better by :func:`_better`, then the lowest AIC."""
    kept = [o for o in options[1:] if _better(options[0][2], o[2])]
    return min(kept, key=lambda o: o[2]["aic"]) if kept else options[0]


def linear_stage(adapter) -> tuple[object, object | None, dict]:
    """(the adapter of the FE's family (the FE, or the FE with a linear element), the adapter
    of the best linear approximation where it replaces the FE by the rule (else None), the
    report's ``linear_stage``)."""
    fit_units, _ = adapter.split()
    fe = fit(_problem(adapter, fit_units, adapter, adapter.base_x0))
    fe_adapter = adapter.with_structure(adapter.structure, fe.x)
    fe_figures = _figures(adapter, adapter, fe, "calibrated FE trunk", adapter.structure.name)
    linear_data = superposition(adapter)
    # Elements only where the levels superpose: on nonlinear data every added linear
    # parameter absorbs a sliver of the amplitude effect, and an element would be named
    # for what is the nonlinearity's.
    elements = _element_fits if linear_data["linear"] else (lambda *args: [])
    tried = [fe_figures]
    scale = static_compliance(adapter, fit_units)
    best = None
    starts = _first_mode_starts(adapter, fe.x, scale)
    for n_modes in range(1, MAX_MODES + 1):
        structure = ModalApproximation(n_modes, scale, adapter.dt_s)
        name = f"{structure.name}_{n_modes}"
        candidate, result = _best_fit(adapter, fit_units, structure, starts)
        plain = (candidate, result, _figures(adapter, candidate, result, structure.label(), name), structure)
        options = [plain] + elements(adapter, fit_units, structure, result.x, name)
        tried += [o[2] for o in options]
        order_best = _best_of(options)
        if best is not None and not _mode_kept(best[2], order_best[2]):
            break
        best = order_best
        f1 = float(result.x[1])
        starts = [structure.extended(result.x, m * f1, sign * 0.1) for m in NEW_MODE_MULTIPLES
                  for sign in (1.0, -1.0)]
    # Elements on the FE only where the plain FE is within reach of the approximations: an
    # element is one parameter or two, and does not turn the FE's hundreds of chi^2 per
    # value on a foreign trunk into the approximation's few (its 20-mode fits are the
    # stage's slowest).
    fe_options = [(fe_adapter, fe, fe_figures, adapter.structure)]
    if fe_figures["excess_chi2"] <= 2.0 * max(best[2]["excess_chi2"], 0.0) + 100.0 * best[2]["n_parameters"]:
        fe_options += elements(adapter, fit_units, adapter.structure, fe.x, adapter.structure.name)
        tried[1:1] = [o[2] for o in fe_options[1:]]
    fe_best = _best_of(fe_options)
    fe_f, best_f = fe_best[2], best[2]
    replaces = (best_f["aic"] < fe_f["aic"] - MIN_AIC_GAIN
                and best_f["heldout_chi2"] <= fe_f["heldout_chi2"] - MIN_HELDOUT_CHI2_DROP)
    chosen = best_f if replaces else fe_f
    summary = {
        "tried": tried,
        "chosen": chosen["name"],
        "chosen_label": chosen["label"],
        "replaces_fe": bool(replaces),
        "reason": (f"the {best_f['label']} fits the fitting levels (chi^2/dof "
                   f"{best_f['chi2_per_dof']:.3g} against the FE's {fe_f['chi2_per_dof']:.3g}) "
                   f"and the held-out levels better (held-out chi^2/dof {best_f['heldout_chi2_per_dof']:.3g} "
                   f"against {fe_f['heldout_chi2_per_dof']:.3g}): the FE's linear dynamics do not "
                   "match the measured trunk's, and the approximation is the baseline" if replaces else
                   "no linear approximation fits the held-out levels materially better than the FE: "
                   "the FE is the baseline"),
        "approximation": _describe(best[3], best[1].x),
        "approximation_name": best_f["name"], "approximation_label": best_f["label"],
        "fe_name": fe_f["name"], "fe_label": fe_f["label"],
        "fe_parameters": dict(zip(adapter.base_names, map(float, fe.x))),
        "linear_elements": {fe_f["name"]: _element_entry(fe_best, fe_figures),
                            best_f["name"]: _element_entry(best, _plain_figures(tried, best))},
        "superposition": linear_data,
        "elements_tried": bool(linear_data["linear"]),
    }
    return fe_best[0], (best[0] if replaces else None), summary


def _describe(structure, x) -> dict:
    return structure.describe(x) if hasattr(structure, "describe") else {}


def _plain_figures(tried: list[dict], option: tuple) -> dict:
    """The figures of the structure ``option`` adds its element to."""
    name = option[2]["name"].split("+")[0]
    return next(t for t in tried if t["name"] == name)


def _element_entry(option: tuple, plain: dict) -> dict | None:
    """The linear element ``option`` names, as a missing-effect entry, or None."""
    _, result, figures, structure = option
    if not isinstance(structure, WithLinearElement):
        return None
    described = structure.describe(result.x)
    name = structure.element
    return {"effect": name, "strength": described["strength"], "ci95": list(result.ci95(name)),
            structure.spec.parameter_name: described[structure.spec.parameter_name],
            "error": figures["error"], "heldout_error": figures["heldout_error"],
            "error_before": plain["error"], "heldout_error_before": plain["heldout_error"],
            "heldout_chi2_drop": plain["heldout_chi2"] - figures["heldout_chi2"],
            "accepted_before": [], "on_probation": False, "stage": "linear"}
