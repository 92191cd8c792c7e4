"""Calibration of the trunk's effective parameters to Table 2, per load case and per subject.

Contract:

- :func:`fit_parameters` fits (stiffness scale, mass scale, damping ratio) of one subject to
  one or more rows with ``scipy.optimize.least_squares`` on the relative errors of d0, ω_n and
  ε, the quantities the experiment identifies; simulated features come from the same
  :func:`~trunklab.datagen.human.identification.identify_response` as the measured ones. The search
  uses the Ritz modes of ``trunklab.datagen.human.reduced``; the reported simulated values are then
  recomputed with the exact model (:class:`~trunklab.datagen.human.model.HumanTrunk`).
- :func:`calibrate_table` runs mode (a), one fit per consistent row (as the paper did), and
  mode (b), one fit per subject over its consistent rows, and returns the report that
  ``trunklab calibrate human`` writes. Inconsistent rows (``trunklab.datagen.human.table``) are not
  fitted in mode (a), do not enter mode (b)'s fit, and are left out of the max-error figures,
  but every row is reported with its flags and with what the model predicts for it.
- :func:`calibrated_parameters` is the cached per-subject (or per-load-case) result for the
  shipped Table 2: cached in the process and on disk (``trunklab.datagen.human.calibration_cache``),
  keyed by the model's source and the table, so separate processes calibrate once.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import least_squares

from trunklab.datagen.errors import InputError
from trunklab.datagen.human import calibration_cache
from trunklab.datagen.human.anthropometry import SUBJECTS, Anthropometry, subject_anthropometry
from trunklab.datagen.human.excitation import DEFAULT_RISE_TIME_S, step_force
from trunklab.datagen.human.identification import ResponseFeatures, identify_response
from trunklab.datagen.human.model import HumanTrunk
from trunklab.datagen.human.newmark import modal_newmark_filter
from trunklab.datagen.human.parameters import TrunkParameters
from trunklab.datagen.human.reduced import ritz_modes
from trunklab.datagen.human.structure import dominant_mode, modal_damping_ratios, rayleigh_damping
from trunklab.datagen.human.table import CONSISTENCY_TOLERANCE, SHIPPED_TABLE2, check_row, load_table, mass_notes

N_MODES = 20
DURATION_S = 2.0
_LOWER = np.array([math.log(0.05), math.log(0.02), 0.02])
_UPPER = np.array([math.log(50.0), math.log(5.0), 0.7])


def _features_ritz(anthropometry, params: TrunkParameters, force_max_N, rise_time_s) -> ResponseFeatures:
    modes = ritz_modes(anthropometry, params.stiffness_scale, N_MODES).scaled(params.mass_scale)
    phi = modes.shapes[0]
    alpha, beta = rayleigh_damping(params.damping_ratio, float(modes.omega_rad_s[dominant_mode(modes, 0)]))
    zeta = modal_damping_ratios(alpha, beta, modes.omega_rad_s)
    t, force = step_force(force_max_N, DURATION_S, rise_time_s)
    q = modal_newmark_filter(modes.omega_rad_s, zeta, force, t[1] - t[0], participation=phi)
    return identify_response(t, phi @ q + modes.residual_t8_flexibility(0) * force, force)


def simulated_features(anthropometry, params, force_max_N, rise_time_s=DEFAULT_RISE_TIME_S) -> ResponseFeatures:
    """Features of the exact model's step response, identified as the experiment would."""
    t, force = step_force(force_max_N, DURATION_S, rise_time_s)
    response = HumanTrunk(anthropometry, params, n_modes=N_MODES).simulate(force, dt_s=t[1] - t[0])
    return identify_response(t, response.t8_displacement_m, force)


def _params(x) -> TrunkParameters:
    return TrunkParameters(stiffness_scale=float(math.exp(x[0])), mass_scale=float(math.exp(x[1])),
                           damping_ratio=float(x[2]))


_TARGET_COLUMNS = ("force_max_N", "overshoot_d0_mm", "wn_Hz", "damping_ratio")


def fit_parameters(anthropometry: Anthropometry, rows, rise_time_s=DEFAULT_RISE_TIME_S) -> TrunkParameters:
    """Least-squares fit of one parameter set to ``rows`` (dicts with Table-2 columns).

    Fits are memoised on their targets, so the CLI report and :func:`calibrated_parameters`
    share them.
    """
    targets = tuple(tuple(float(r[c]) for c in _TARGET_COLUMNS) for r in rows)
    if not targets:
        raise InputError("calibration: no consistent rows to fit")
    return _fit(anthropometry, targets, float(rise_time_s))


@lru_cache(maxsize=64)
def _fit(anthropometry: Anthropometry, targets: tuple, rise_time_s: float) -> TrunkParameters:
    rows = [dict(zip(_TARGET_COLUMNS, t)) for t in targets]

    def residuals(x):
        params = _params(x)
        out = []
        for row in rows:
            try:
                f = _features_ritz(anthropometry, params, row["force_max_N"], rise_time_s)
            except InputError:  # over-damped trial: no oscillation left to identify
                out += [1.0, 1.0, 1.0]
                continue
            out += [f.d0_m / (row["overshoot_d0_mm"] / 1000.0) - 1.0, f.wn_Hz / row["wn_Hz"] - 1.0,
                    f.damping_ratio / row["damping_ratio"] - 1.0]
        return np.array(out)

    zeta0 = float(np.mean([r["damping_ratio"] for r in rows]))
    best = None
    for x0 in ([0.0, math.log(0.5), zeta0], [math.log(3.0), math.log(0.3), zeta0]):
        result = least_squares(residuals, np.clip(x0, _LOWER + 1e-9, _UPPER - 1e-9),
                               bounds=(_LOWER, _UPPER), x_scale=[1.0, 1.0, 0.1], diff_step=1e-4)
        if best is None or result.cost < best.cost:
            best = result
        if best.cost < 1e-10:
            break
    return _params(best.x)


_FEATURES = (("d0", "d0_m", "overshoot_d0_mm", 1000.0), ("K", "K_N_per_m", "K_N_per_m", 1.0),
             ("M", "M_kg", "M_kg", 1.0), ("wn", "wn_Hz", "wn_Hz", 1.0), ("wd", "wd_Hz", "wd_Hz", 1.0),
             ("damping_ratio", "damping_ratio", "damping_ratio", 1.0))


def _row_report(row, params: TrunkParameters | None, anthropometry, rise_time_s) -> dict:
    flags = check_row(row)
    report = {"subject": row["subject"], "force_max_N": float(row["force_max_N"]), "consistent": not flags,
              "inconsistencies": flags, "notes": mass_notes(row),
              "measured": {name: float(row[column]) for name, _, column, _ in _FEATURES}}
    report["measured"]["d0_mm"] = report["measured"].pop("d0")
    if params is None:
        report.update(parameters=None, simulated=None, rel_error=None)
        return report
    feats = simulated_features(anthropometry, params, float(row["force_max_N"]), rise_time_s).as_dict()
    simulated = {name: feats[attr] * scale for name, attr, _, scale in _FEATURES}
    simulated["d0_mm"] = simulated.pop("d0")
    report["parameters"] = {"stiffness_scale": params.stiffness_scale, "mass_scale": params.mass_scale,
                            "damping_ratio": params.damping_ratio}
    report["simulated"] = simulated
    report["rel_error"] = {k: simulated[k] / report["measured"][k] - 1.0 for k in simulated}
    return report


def _summary(rows: list[dict]) -> dict:
    scored = [r for r in rows if r["consistent"] and r["rel_error"] is not None]
    def worst(key):
        return max((abs(r["rel_error"][key]) for r in scored), default=None)
    return {"max_rel_error_d0": worst("d0_mm"), "max_rel_error_wn": worst("wn"),
            "max_rel_error_damping_ratio": worst("damping_ratio"), "n_rows_scored": len(scored), "rows": rows}


def calibrate_table(path=SHIPPED_TABLE2, rise_time_s=DEFAULT_RISE_TIME_S, progress=False) -> dict:
    table = load_table(path)
    rows = table.to_dict("records")
    unknown = sorted({r["subject"] for r in rows} - set(SUBJECTS))
    if unknown:
        raise InputError(f"table: column 'subject' has unknown subject {unknown[0]!r}; known: {', '.join(SUBJECTS)}")
    from trunklab.datagen.progress import progress_bar

    per_load_case, per_subject, subject_params = [], [], {}
    for subject in progress_bar(sorted({r["subject"] for r in rows}), desc="calibrate", enabled=progress):
        anthropometry = subject_anthropometry(subject)
        mine = [r for r in rows if r["subject"] == subject]
        consistent = [r for r in mine if not check_row(r)]
        for row in mine:
            params = fit_parameters(anthropometry, [row], rise_time_s) if not check_row(row) else None
            per_load_case.append(_row_report(row, params, anthropometry, rise_time_s))
        params = fit_parameters(anthropometry, consistent, rise_time_s) if consistent else None
        subject_params[subject] = None if params is None else params.__dict__.copy()
        for row in mine:
            per_subject.append(_row_report(row, params, anthropometry, rise_time_s))
    return {
        "model": "human",
        "table": str(path),
        "rise_time_s": rise_time_s,
        "consistency_tolerance": CONSISTENCY_TOLERANCE,
        "per_load_case": _summary(per_load_case),
        "per_subject": {**_summary(per_subject), "parameters": subject_params},
    }


@lru_cache(maxsize=16)
def _calibrated(subject: str, mode: str, force_max_N: float | None) -> TrunkParameters:
    anthropometry = subject_anthropometry(subject)
    rows = [r for r in load_table(SHIPPED_TABLE2).to_dict("records") if r["subject"] == subject]
    if mode == "per_load_case":
        rows = [r for r in rows if r["force_max_N"] == force_max_N]
        if not rows:
            raise InputError(f"force_max_N: no Table-2 row for {subject} at {force_max_N!r} N")
        flags = check_row(rows[0])
        if flags:
            what = "; ".join(f"{f['relation']} off by {100 * f['rel_difference']:+.1f}%" for f in flags)
            raise InputError(f"force_max_N: the {subject} row at {force_max_N:g} N is inconsistent ({what}); not fitted")
    rows = [r for r in rows if not check_row(r)]
    key = calibration_cache.cache_key(SHIPPED_TABLE2, subject, mode, force_max_N)
    cached = calibration_cache.load(key)
    if cached is not None:
        return cached
    params = fit_parameters(anthropometry, rows)
    calibration_cache.store(key, params)
    return params


def calibrated_parameters(subject: str, mode: str = "per_subject", force_max_N: float | None = None) -> TrunkParameters:
    """Calibrated parameters of a Table-1 subject from the shipped Table 2 (cached)."""
    if mode not in ("per_subject", "per_load_case"):
        raise InputError(f"mode: {mode!r} must be 'per_subject' or 'per_load_case'")
    if mode == "per_load_case" and force_max_N is None:
        raise InputError("force_max_N: per_load_case calibration needs a force level (90, 100 or 120 N)")
    return _calibrated(subject, mode, None if force_max_N is None else float(force_max_N))
