"""Ablation of the elephant reproduction: which cause moves which row of the paper's table.

Contract: :func:`run_ablation(n_trials, seed, variants)` runs
:func:`trunklab.datagen.elephant.reproduce.reproduce` once per variant, all with the same trial
seeds, and returns a JSON-ready dict: per variant the rows compared with the seed paper
(tip RMAE B and BE, the slope of the curvature law's adjusted R^2 over segments 1..9,
the simulated volume %MAE) plus the figures that explain them (mean tip path, the tip's
deviation from linear-in-time progress, RMAE as a ratio of means and under the earlier
scoring of unclassified trials in their intended class), and per row each variant's change
against the baseline. Not a test: nothing here asserts a figure.
``python -m trunklab.bench.elephant_ablation [--trials 12] [--seed 0] [--variants a,b,...]
--json OUT`` writes it.

Variants (each one change against the baseline, except the combinations named as such):

* ``baseline``: the pipeline as ``trunklab elephant reproduce`` runs it;
* ``linear_profile``: trials whose force programme progresses as Eqs. 15-16 interpolate
  (b = t/T over the whole trial, no minimum jerk, no hold);
* ``no_hold``: minimum jerk over the whole trial (no 20 % hold at the end): the hold's share
  of the profile mismatch;
* ``trial_targets``: the reproduction driven with the trial's own K(t), L(t) instead of the
  interpolation: what is left is the laws' and the dynamics' error;
* ``paper_length``: bending bumps four times wider (nearly uniform bending), so mean tip
  paths approach the paper's, about 0.8 m (its MAE / RMAE: 0.0365 / 0.0452 for B,
  0.0411 / 0.0523 for BE);
* ``paper_length_linear``: both of the above;
* ``hydrostatic``: the ``hydrostatic_pressure`` effect at strength 5 (bulk modulus 5 MPa);
* ``measured_noisy``: K, L and the scored backbone from ellipse fits to dorsal markers with
  0.5 mm noise, and 0.25 mm of noise on the estimator's node positions: data like the paper's;
* ``smooth_estimate``: smoothness weight 1e-3 instead of the L-curve corner;
* ``linear_hydrostatic``: the linear profile and the hydrostatic term together.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

PAPER_ROWS = {"tip_rmae_B_pct": 4.52, "tip_rmae_BE_pct": 5.23,
              "r2_adj_curvature_slope_per_segment": "negative (falls distally, Fig. S11)",
              "volume_pct_mae": "small (Fig. 2)", "tip_path_m": {"B": 0.0365 / 0.0452, "BE": 0.0411 / 0.0523}}

VARIANTS = {
    "baseline": {},
    "linear_profile": {"trial_options": {"progress_profile": "linear"}},
    "no_hold": {"trial_options": {"rise_fraction": 1.0}},
    "trial_targets": {"targets": "trial"},
    "paper_length": {"trial_options": {"bump_width_scale": 4.0}},
    "paper_length_linear": {"trial_options": {"bump_width_scale": 4.0, "progress_profile": "linear"}},
    "hydrostatic": {"hidden": "hydrostatic_pressure=5"},
    "measured_noisy": {"trial_options": {"dorsal_markers": True, "noise_m": 5e-4},
                       "shapes_from": "measured", "noise_m": 2.5e-4},
    "smooth_estimate": {"smoothness_weight": 1e-3},
    "linear_hydrostatic": {"trial_options": {"progress_profile": "linear"}, "hidden": "hydrostatic_pressure=5"},
}
ROWS = ("tip_rmae_B_pct", "tip_rmae_BE_pct", "r2_adj_curvature_slope_per_segment", "volume_pct_mae")


def _slope(values) -> float:
    y = np.asarray(values, dtype=float)
    return float(np.polyfit(np.arange(1, y.size + 1), y, 1)[0])


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def summarise(result: dict) -> dict:
    """The paper's rows and their explaining figures from one ``reproduce`` result."""
    err = result["errors"]
    trials = err["per_trial"]
    out = {"tip_rmae_B_pct": err["tip_rmae_B"], "tip_rmae_BE_pct": err["tip_rmae_BE"],
           "r2_adj_curvature": result["laws"]["curvature_deg_m"]["r2_adj"],
           "r2_adj_curvature_slope_per_segment": _slope(result["laws"]["curvature_deg_m"]["r2_adj"]),
           "volume_pct_mae": err["volume_pct_mae"],
           "volume_pct_mae_synthetic_trials": err["volume_pct_mae_synthetic_trials"],
           "tip_mae_m": {"B": err["tip_mae_m_B"], "BE": err["tip_mae_m_BE"]},
           "force_rel_error": result["force_estimation"]["force_rel_error"],
           "smoothness_weight": result["force_estimation"]["l_curve"]["smoothness_weight"],
           "movement_classes": {c: sum(t["movement_class"] == c for t in trials) for c in ("B", "BE", "none")}}
    for cls in ("B", "BE"):
        rows = [t for t in trials if t["movement_class"] == cls]
        # The earlier scoring: a trial below both thresholds counted in its intended class.
        as_intended = [t for t in trials if (t["movement_class"] if t["movement_class"] != "none"
                                             else t["intended_class"]) == cls]
        out[f"tip_path_m_{cls}"] = float(np.mean([t["tip_path_m"] for t in rows])) if rows else None
        out[f"tip_progress_deviation_{cls}"] = (float(np.mean([t["tip_progress_deviation"] for t in rows]))
                                                if rows else None)
        # Two readings of "average RMAE": the mean of per-trial ratios (ours, the natural
        # one) and the ratio of the mean MAE to the mean path; and the earlier trial set.
        out[f"tip_rmae_{cls}_ratio_of_means_pct"] = (
            100 * float(np.mean([t["tip_mae_m"] for t in rows]) / np.mean([t["tip_path_m"] for t in rows]))
            if rows else None)
        out[f"tip_rmae_{cls}_as_intended_pct"] = (float(np.mean([t["tip_rmae_pct"] for t in as_intended]))
                                                  if as_intended else None)
    out["tip_rmae_none_pct"] = err.get("tip_rmae_none")
    return out


def run_ablation(n_trials: int = 12, seed: int = 0, variants=tuple(VARIANTS)) -> dict:
    """Every variant on the same seeds; see the module docstring."""
    from trunklab.datagen.effects.base import parse_effect_spec
    from trunklab.datagen.elephant.reproduce import reproduce

    summaries, seconds = {}, {}
    for name in variants:
        options = dict(VARIANTS[name])
        hidden = options.pop("hidden", None)
        effects = () if hidden is None else (parse_effect_spec(hidden, model="elephant"),)
        start = time.perf_counter()
        result = reproduce(n_trials, seed, effects=effects, progress=False, **options)
        seconds[name] = time.perf_counter() - start
        summaries[name] = summarise(result)
        summaries[name]["per_trial"] = result["errors"]["per_trial"]
        print(f"{name}: " + ", ".join(f"{r} {_fmt(summaries[name][r])}" for r in ROWS)
              + f"  ({seconds[name]:.0f} s)", file=sys.stderr)
    effects_on_rows = {}
    if "baseline" in summaries:
        base = summaries["baseline"]
        # None where a variant has no trial of the class (e.g. no trial reaches BE).
        effects_on_rows = {row: {name: (None if s[row] is None or base[row] is None else s[row] - base[row])
                                 for name, s in summaries.items() if name != "baseline"}
                           for row in ROWS}
    return {"n_trials": int(n_trials), "seed": int(seed), "paper": PAPER_ROWS,
            "variants": {name: {k: v for k, v in VARIANTS[name].items()} for name in variants},
            "results": summaries, "change_against_baseline": effects_on_rows, "wall_s": seconds}


def main(argv=None) -> int:
    from trunklab.datagen.errors import InputError

    parser = argparse.ArgumentParser(prog="python -m trunklab.bench.elephant_ablation",
                                     description="ablation of the elephant reproduction against seed 001")
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated, from: {', '.join(VARIANTS)}")
    parser.add_argument("--json", required=True, metavar="OUT")
    args = parser.parse_args(argv)
    try:
        names = [v.strip() for v in args.variants.split(",") if v.strip()]
        unknown = [v for v in names if v not in VARIANTS]
        if unknown or not names:
            raise InputError(f"--variants: unknown {', '.join(unknown) or '(none given)'}; "
                             f"known: {', '.join(VARIANTS)}")
        if not 2 <= args.trials <= 200 or args.seed < 0:
            raise InputError("--trials must be in [2, 200] and --seed >= 0")
        folder = Path(args.json).parent
        if str(folder) and not folder.is_dir():
            raise InputError(f"--json: folder {folder} does not exist")
        result = run_ablation(args.trials, args.seed, names)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    with open(args.json, "w") as fh:
        json.dump(result, fh, indent=2)
    print(args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
