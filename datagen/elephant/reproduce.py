"""The seed-001 pipeline on synthetic trials: trials -> force estimation -> laws -> reproduction.

Contract: :func:`reproduce(n_trials, seed)` returns a JSON-ready dict with ``force_estimation``
(incl. ``force_rel_error`` against the true synthetic forces and its growth with noise),
``laws`` (coefficients, R^2, adjusted R^2, RMSE per segment), ``errors`` (per-segment K and
L MAE for B, BE and unclassified trials, ``tip_mae_*``, ``tip_rmae_B``, ``tip_rmae_BE``,
``tip_rmae_none``, ``volume_pct_mae``), ``correlation_signs`` (booleans) and ``paper`` (the published figures side by side).

Steps, as in the paper:

1. seeded reaching trials (:mod:`trunklab.datagen.elephant.synthetic`); the estimator sees all 50
   node trajectories (the paper's ellipse-fitted sections), optionally with noise;
2. per-step force estimation (:mod:`trunklab.datagen.elephant.estimation`), smoothness weight by
   the L-curve on the first trial;
3. Eqs. 12-14 fitted per segment on the pooled (K, L, estimated forces) samples;
4. each trial's initial and final (K, L) interpolated at 100 Hz (Eqs. 15-16), the laws
   inverted to forces, the forward model driven with them, and the simulated backbone
   compared with the trial's: curvature and length MAE per segment, tip MAE (x-z plane)
   and tip RMAE = MAE / length of the trial's tip path (the paper's rel_MAE), and the
   volume's mean absolute deviation from the resting volume in percent.

Trials are scored by their kinematic class (the paper's thresholds, as its Table 1 is); a trial
below both thresholds is scored apart as ``none`` (``tip_rmae_none`` ...) and listed in
``errors["unclassified_trials"]`` with its intended class. ``errors["per_trial"]`` lists, per
trial, its label, its intended class, the tip path length, tip MAE and RMAE, the volume
deviation, and ``tip_progress_deviation``: the mean over samples of |p(t) - t/T|, p the
tip's progress along its start-to-end chord (0 for a trial that progresses as Eqs. 15-16
interpolate).

Ablation options (keyword arguments, the defaults being the pipeline above; used by
``python -m trunklab.bench.elephant_ablation``): ``trial_options`` are passed to
:func:`generate_reaching_trials` (progress profile, reach scales, durations, dorsal
markers and their noise); ``smoothness_weight`` fixes lam_S instead of the L-curve;
``shapes_from="measured"`` takes K, L and the scored backbone from the measurement frame
(e.g. ellipse-fitted dorsal markers) instead of the noise-free centres; ``targets="trial"``
drives the reproduction with the trial's own K(t), L(t) at 100 Hz instead of Eqs. 15-16,
which separates the interpolation's share of the error from the laws' and the dynamics'.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.elephant.dynamics import CONTROL_HZ, simulate_batch
from trunklab.datagen.elephant.kinematics import segment_curvature, segment_lengths, trunk_volume
from trunklab.datagen.elephant.laws import fit_stereotypical_laws, invert_laws
from trunklab.datagen.elephant.reaching import interpolate_shapes
from trunklab.datagen.elephant.synthetic import generate_reaching_trials, trials_from_frame
from trunklab.datagen.errors import InputError
from trunklab.datagen.elephant.trunk import ElephantTrunk

PAPER = {
    "tip_rmae_pct": {"B": 4.52, "BE": 5.23},
    "tip_mae_m": {"B": 0.0365, "BE": 0.0411},
    "curvature_mae_deg_m_seg1_to_9": {"B": [5.72, 8.59, 0.57, 13.7, 15.5, 34.3, 37.6, 36.2, 39.5],
                                      "BE": [10.9, 8.02, 10.3, 13.2, 31.5, 39.7, 46.1, 55.5, 58.1]},
    "length_mae_m_seg1_to_9_BE": [6.65e-3, 6.89e-3, 6.38e-3, 7.78e-3, 5.38e-3, 10.8e-3, 10.9e-3,
                                  18.8e-3, 20.8e-3],
    "correlation_signs": {"F_R_vs_F_mL": "negative", "F_R_vs_L": "positive", "K_vs_dF_L": "positive"},
}
NOISE_LEVELS_M = (0.0, 2.5e-4, 1e-3)
SHAPE_SOURCES = ("truth", "measured")
TARGETS = ("interpolated", "trial")


def _rel_error(est, true) -> float:
    return float(np.linalg.norm(est - true) / np.linalg.norm(true))


def _slope(values) -> float:
    y = np.asarray(values, dtype=float)
    return float(np.polyfit(np.arange(1, y.size + 1), y, 1)[0])


def _estimate_all(trunk, truth, lam, rng, noise_m=0.0, trials=None, window=slice(None)):
    from trunklab.datagen.elephant.estimation import StepProblem, estimate_forces

    problem = StepProblem(trunk)
    out = []
    for k in (range(len(truth.t_s)) if trials is None else trials):
        pos = truth.positions_m[k][window]
        if noise_m > 0:
            pos = pos + rng.normal(0.0, noise_m, pos.shape)
        out.append(estimate_forces(trunk, truth.t_s[k][window], pos, lam, problem))
    return out


def _tip_progress_deviation(tip_xz: np.ndarray) -> float:
    """Mean |p(t) - t/T| of the tip's progress p along its start-to-end chord (x-z)."""
    chord = tip_xz[-1] - tip_xz[0]
    norm2 = float(chord @ chord)
    if norm2 <= 0:
        return float("nan")
    progress = (tip_xz - tip_xz[0]) @ chord / norm2
    return float(np.mean(np.abs(progress - np.linspace(0.0, 1.0, tip_xz.shape[0]))))


def _correlations(K, L, F):
    """Per-segment Pearson correlations of the three expected pairs."""
    pairs = {"F_R_vs_F_mL": (F[..., 2], F[..., 1]), "F_R_vs_L": (F[..., 2], L), "K_vs_dF_L": (K, F[..., 0])}
    out = {}
    for name, (a, b) in pairs.items():
        out[name] = [float(np.corrcoef(a[:, s], b[:, s])[0, 1]) for s in range(a.shape[1])]
    return out


def reproduce(n_trials: int = 12, seed: int = 0, noise_m: float = 0.0, effects=(),
              progress: bool = True, trial_options: dict | None = None,
              smoothness_weight: float | None = None, shapes_from: str = "truth",
              targets: str = "interpolated") -> dict:
    """Run the pipeline; see the module docstring."""
    from trunklab.datagen.progress import progress_bar

    from trunklab.datagen.elephant.estimation import choose_smoothness_weight

    if shapes_from not in SHAPE_SOURCES:
        raise InputError(f"shapes_from must be one of {', '.join(SHAPE_SOURCES)}, got {shapes_from!r}")
    if targets not in TARGETS:
        raise InputError(f"targets must be one of {', '.join(TARGETS)}, got {targets!r}")
    if smoothness_weight is not None and not (np.isfinite(smoothness_weight) and smoothness_weight >= 0):
        raise InputError(f"smoothness_weight must be >= 0, got {smoothness_weight!r}")
    trunk = ElephantTrunk(effects=effects)
    rng = np.random.default_rng(seed + 1)
    bar = progress_bar(total=5, desc="elephant reproduce", enabled=progress)
    frame, truth = generate_reaching_trials(n_trials, seed, trunk=trunk, **(trial_options or {}))
    classes = frame.groupby("trial")["movement_class"].first().to_dict()
    bar.update()

    # The L-curve and the noise study use the first 1.2 s of trial 0 (enough steps for the
    # smoothness term to matter, and it keeps a default run near a minute).
    probe = slice(0, 121)
    if smoothness_weight is None:
        lcurve = choose_smoothness_weight(trunk, truth.t_s[0][probe], truth.positions_m[0][probe])
    else:
        lcurve = {"smoothness_weight": float(smoothness_weight), "fixed": True}
    lam = lcurve["smoothness_weight"]
    estimates = _estimate_all(trunk, truth, lam, rng, noise_m)
    est_f = [e.segment_forces_N for e in estimates]
    true_f = truth.segment_forces_N
    per_var = {name: _rel_error(np.concatenate([e[..., v] for e in est_f]),
                                np.concatenate([t[..., v] for t in true_f]))
               for v, name in enumerate(("dF_L", "F_mL", "F_R"))}
    noise_study = []
    for level in NOISE_LEVELS_M:
        sub = _estimate_all(trunk, truth, lam, rng, level, trials=[0], window=probe)
        noise_study.append({"noise_m": level,
                            "force_rel_error": _rel_error(sub[0].segment_forces_N, true_f[0][probe])})
    force_estimation = {
        "force_rel_error": _rel_error(np.concatenate(est_f), np.concatenate(true_f)),
        "force_rel_error_by_variable": per_var,
        "identifiability": "per segment (dF_L, F_mL, F_R); see datagen/elephant/estimation.py",
        "noise_m": noise_m,
        "noise_study": noise_study,
        "l_curve": lcurve,
        "per_trial": [e.report() for e in estimates],
        "n_failed_steps": int(sum(e.failed.sum() for e in estimates)),
    }
    bar.update()

    if shapes_from == "truth":
        centres = [p[:, ::5, :] for p in truth.positions_m]
    else:  # what the measurement frame holds (noisy or ellipse-fitted centres)
        measured = trials_from_frame(frame)
        centres = [measured[k][1] for k in range(len(truth.t_s))]
    K_all = np.concatenate([segment_curvature(c) for c in centres])
    L_all = np.concatenate([segment_lengths(c) for c in centres])
    F_all = np.concatenate(est_f)
    laws = fit_stereotypical_laws(K_all, L_all, F_all)
    corr = _correlations(K_all, L_all, F_all)
    bar.update()

    # Reproduction through the forward model, all trials in one batch.
    controls, n_ctrl = [], []
    for k, c in enumerate(centres):
        K, L = segment_curvature(c), segment_lengths(c)
        if targets == "interpolated":
            _, Kt, Lt = interpolate_shapes(K[0], K[-1], L[0], L[-1], truth.duration_s[k], CONTROL_HZ)
        else:  # the trial's own shapes at the control rate, the same sample count
            n_c = int(np.floor(truth.duration_s[k] * CONTROL_HZ + 1e-9))
            Kt, Lt = K[:n_c], L[:n_c]
        controls.append(invert_laws(laws, Kt, Lt))
        n_ctrl.append(Kt.shape[0])
    n_max = max(n_ctrl)
    padded = np.stack([np.concatenate([f, np.repeat(f[-1:], n_max - f.shape[0], 0)]) for f in controls])
    sim = simulate_batch(trunk, padded, n_max / CONTROL_HZ)
    bar.update()

    # Scored by the kinematic class, as the paper's Table 1 is (its classes come from the
    # curvature and elongation thresholds); trials below both thresholds ("none") are
    # scored apart, not in the class their force programme was meant to produce.
    per_class = {"B": [], "BE": [], "none": []}
    volume_dev, volume_dev_truth, per_trial = [], [], []
    for k, c in enumerate(centres):
        n_t = c.shape[0]
        sim_pos = sim.positions_m[k, :n_t]
        sim_c = sim_pos[:, ::5, :]
        k_mae = np.mean(np.abs(segment_curvature(sim_c) - segment_curvature(c)), axis=0)
        l_mae = np.mean(np.abs(segment_lengths(sim_c) - segment_lengths(c)), axis=0)
        tip_err = np.linalg.norm((sim_c[:, -1] - c[:, -1])[:, [0, 2]], axis=1)
        path = float(np.sum(np.linalg.norm(np.diff(c[:, -1, :][:, [0, 2]], axis=0), axis=1)))
        rest_volume = float(trunk_volume(truth.positions_m[k][0]))
        volume_dev.append(100 * np.mean(np.abs(trunk_volume(sim_pos) - rest_volume)) / rest_volume)
        volume_dev_truth.append(100 * np.mean(np.abs(trunk_volume(truth.positions_m[k]) - rest_volume)) / rest_volume)
        label = classes[k]
        per_class[label].append({"k_mae": k_mae, "l_mae": l_mae, "tip_mae": float(tip_err.mean()),
                                 "tip_rmae_pct": 100 * float(tip_err.mean()) / max(path, 1e-9)})
        per_trial.append({"trial": k, "movement_class": label, "intended_class": truth.intended_class[k],
                          "duration_s": float(truth.duration_s[k]), "tip_path_m": path,
                          "tip_mae_m": float(tip_err.mean()),
                          "tip_rmae_pct": per_class[label][-1]["tip_rmae_pct"],
                          "volume_pct_mae": float(volume_dev[-1]),
                          "volume_pct_mae_synthetic_trial": float(volume_dev_truth[-1]),
                          "tip_progress_deviation": _tip_progress_deviation(c[:, -1][:, [0, 2]])})
    errors: dict = {"n_trials": {c: len(v) for c, v in per_class.items()},
                    "unclassified_trials": {str(k): truth.intended_class[k]
                                            for k, c in classes.items() if c == "none"}}
    for cls, rows in per_class.items():
        if not rows:
            errors.update({f"curvature_mae_deg_m_{cls}": None, f"length_mae_m_{cls}": None,
                           f"tip_mae_m_{cls}": None, f"tip_rmae_{cls}": None})
            continue
        errors[f"curvature_mae_deg_m_{cls}"] = np.mean([r["k_mae"] for r in rows], axis=0).tolist()
        errors[f"length_mae_m_{cls}"] = np.mean([r["l_mae"] for r in rows], axis=0).tolist()
        errors[f"tip_mae_m_{cls}"] = float(np.mean([r["tip_mae"] for r in rows]))
        errors[f"tip_rmae_{cls}"] = float(np.mean([r["tip_rmae_pct"] for r in rows]))
    errors["volume_pct_mae"] = float(np.mean(volume_dev))
    errors["volume_pct_mae_synthetic_trials"] = float(np.mean(volume_dev_truth))
    errors["per_trial"] = per_trial
    all_k = [r["k_mae"] for rows in per_class.values() for r in rows]
    r2_adj_k = laws.metrics["curvature"]["r2_adj"]
    signs = {
        "F_R_vs_F_mL_negative": bool(np.median(corr["F_R_vs_F_mL"]) < 0),
        "F_R_vs_L_positive": bool(np.median(corr["F_R_vs_L"]) > 0),
        "K_vs_dF_L_positive": bool(np.median(corr["K_vs_dF_L"]) > 0),
        "r2_adj_curvature_falls_distally": bool(_slope(r2_adj_k) < 0),
        "curvature_error_rises_distally": bool(_slope(np.mean(all_k, axis=0)) > 0),
    }
    bar.update()
    bar.close()
    return {
        "model": "elephant",
        "n_trials": int(n_trials),
        "seed": int(seed),
        "movement_classes": {str(k): v for k, v in classes.items()},
        "force_estimation": force_estimation,
        "laws": laws.to_dict(),
        "errors": errors,
        "correlations": corr,
        "correlation_signs": signs,
        "paper": PAPER,
        "dt_s": sim.dt_s,
    }
