"""Where the human baseline fails: residual summaries by force level and time, with trends.

For each trial (one force level): the relative RMS and chi^2 of the residual; the gain
error ``g`` of the least-squares fit ``measured = (1 + g) model`` (g > 0: the trunk moved
more than the model, i.e. it is softer at that force); and the RMS residual in eight equal
time windows (onset and first overshoot, ringing, release, rest). A linear model obeys
homogeneity, so a trend of ``g`` with force level (t statistic beyond 3) says the response
per newton changes with amplitude: the signature of an amplitude-dependent stiffness or
damping (REFERENCE.md, "Signs of nonlinearity"). The trend of the residual with time says
whether the misfit grows through the decay (damping law) or sits at the peaks (stiffness).
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.metrics import linear_trend, relative_rms

N_WINDOWS = 8


def localise_human(trials, residual: np.ndarray, sigma: float) -> dict:
    per_trial, start = [], 0
    windows = np.zeros((len(trials), N_WINDOWS))
    for k, trial in enumerate(trials):
        stop = start + trial.n_samples
        r = residual[start:stop]
        measured = trial.displacement_m
        model = measured - r
        gain = float((measured - model) @ model / max(model @ model, 1e-300))
        chunks = np.array_split(r, N_WINDOWS)
        windows[k] = [np.sqrt(np.mean(c**2)) for c in chunks]
        per_trial.append({
            "trial": trial.trial,
            "force_max_N": trial.force_max_N,
            "relative_rms": relative_rms(r, measured),
            "chi2_per_sample": float(np.mean((r / sigma) ** 2)),
            "gain_error": gain,
            "peak_measured_mm": float(np.max(np.abs(measured)) * 1e3),
            "peak_model_mm": float(np.max(np.abs(model)) * 1e3),
        })
        start = stop
    force = np.array([p["force_max_N"] for p in per_trial])
    window_rms = windows.mean(axis=0)
    worst_trial = max(per_trial, key=lambda p: p["relative_rms"])
    return {
        "per_force_level": per_trial,
        "trend_gain_error_vs_force": linear_trend(force, [p["gain_error"] for p in per_trial]),
        "trend_relative_rms_vs_force": linear_trend(force, [p["relative_rms"] for p in per_trial]),
        "residual_rms_by_time_window_mm": [float(w * 1e3) for w in window_rms],
        "trend_residual_vs_time": linear_trend(np.arange(N_WINDOWS), window_rms / max(sigma, 1e-300)),
        "worst_force_level_N": worst_trial["force_max_N"],
        "worst_time_window": int(np.argmax(window_rms)),
    }
