"""Seeded synthetic reaching trials, driven by smooth force programmes through the rod model.

Contract: :func:`generate_reaching_trials` returns (DataFrame in the docs/diagnosis.md elephant
schema ``trial, movement_class, t_s, section, x_m, y_m, z_m`` with section 1..10 base to
tip, and a :class:`TrialTruth` with the applied per-segment forces and the full 50-node
motion). The same seed gives the same data. ``movement_class`` is computed from the
backbone with the paper's thresholds (:func:`trunklab.datagen.elephant.kinematics.movement_class`),
not copied from the intended class, so a trial meant as BE that elongates less than
0.02 m is labelled what it is.

Force programmes (the reaching synergy of :mod:`trunklab.datagen.elephant.synergy`,
drawn at random here by :func:`draw_synergy`). Forces are set as stresses times the rest area of the rods that carry
them (longitudinal rod area for dF_L and F_mL, radial rod area for F_R), so distal segments
get proportionally smaller forces. Each trial starts at rest (static equilibrium) under a
resting tone and moves, by a minimum-jerk blend over the first 80 % of its duration
T ~ U(1, 3) s, to a target pattern, then holds:

* tone: F_mL ~ U(110, 150) kPa, F_R ~ U(10, 30) kPa, dF_L = 0;
* bending: dF_L = sigma_bend * w(s), w a Gaussian bump along the trunk (random centre and
  width: varied reaching targets), sigma_bend ~ U(100, 300) kPa for B and U(130, 200) kPa for
  BE, dorsal side only (dF_L >= 0) so the curvature norm K and dF_L share a sign;
* elongation (BE only): F_R ~ U(200, 300) kPa while the longitudinal muscles relax to
  F_mL = dF_L / 2 + U(2, 10) kPa: the hydrostat antagonism described by Dagenais et al.
  (seed 001). In B trials F_R stays at its tone and F_mL = max(tone, dF_L / 2 + 2 kPa), so
  the ventral rod never pushes.

This synergy is an assumption of the generator. What is tested downstream is whether the
estimated forces recover it, and whether the physics makes radial contraction lengthen a
segment and differential longitudinal force curve it.

Ablation options (keyword arguments of :func:`generate_reaching_trials`; the defaults are
the trials above). ``progress_profile="linear"`` replaces the minimum-jerk blend and its hold
by the convex weight of the paper's Eqs. 15-16, b(t_j) = t_j / T for t_j = j / 100 Hz over the
whole duration, so the force programme progresses as the reproduction's interpolation does.
``rise_fraction`` (default 0.8) is the fraction of T over which the minimum-jerk blend rises
(1: no hold). ``bend_scale`` multiplies the drawn bending stress and ``bump_width_scale`` the
drawn bump width (longer reaches). The random draws themselves, and so every other number of
a seed's trials, are unchanged by any of these.

Noise: optional i.i.d. Gaussian noise of ``noise_m`` (m, per coordinate) on the recorded
centres; with ``dorsal_markers=True`` the centres are instead reconstructed by fitting
ellipses to noisy dorsal markers (:mod:`trunklab.datagen.elephant.markers`), as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from trunklab.datagen.elephant.dynamics import CONTROL_HZ, simulate_batch
from trunklab.datagen.elephant.kinematics import movement_class
from trunklab.datagen.elephant.synergy import Synergy, synergy_programme
from trunklab.datagen.elephant.synergy import muscle_areas_m2  # noqa: F401  (kept importable from here)
from trunklab.datagen.elephant.trunk import ElephantTrunk
from trunklab.datagen.errors import InputError

SCHEMA_COLUMNS = ("trial", "movement_class", "t_s", "section", "x_m", "y_m", "z_m")
KPA = 1.0e3
TONE_LONGITUDINAL_KPA = (110.0, 150.0)
TONE_RADIAL_KPA = (10.0, 30.0)
BEND_KPA = {"B": (100.0, 300.0), "BE": (130.0, 200.0)}
RADIAL_KPA = (200.0, 300.0)
RELAXED_LONGITUDINAL_KPA = (2.0, 10.0)
RISE_FRACTION = 0.8
PROGRESS_PROFILES = ("minimum_jerk", "linear")


@dataclass(frozen=True)
class TrialTruth:
    """The hidden truth of each trial (lists indexed by trial number)."""

    t_s: list  # (n_t,) per trial
    segment_forces_N: list  # (n_t, 9, 3) applied (dF_L, F_mL, F_R) at each sample
    positions_m: list  # (n_t, 50, 3) all nodes, noise-free
    intended_class: list  # "B" or "BE"
    duration_s: list


def draw_synergy(rng: np.random.Generator, intended: str, bend_scale: float = 1.0,
                 bump_width_scale: float = 1.0, rise_fraction: float = RISE_FRACTION) -> Synergy:
    """Random reach numbers of class ``intended`` ("B" or "BE"), drawn from ``rng`` in a
    fixed order (tone, bump, then the elongation numbers) as the module docstring says;
    the drawn bending stress and bump width are then multiplied by the two scales."""
    if intended not in BEND_KPA:
        raise InputError(f"movement class must be 'B' or 'BE', got {intended!r}")
    tone_ml = rng.uniform(*TONE_LONGITUDINAL_KPA)
    tone_r = rng.uniform(*TONE_RADIAL_KPA)
    centre, width = rng.uniform(0.3, 0.9), bump_width_scale * rng.uniform(0.15, 0.4)
    bend = bend_scale * rng.uniform(*BEND_KPA[intended])
    if intended == "BE":
        radial, relaxed, floor = rng.uniform(*RADIAL_KPA), rng.uniform(*RELAXED_LONGITUDINAL_KPA), 0.0
    else:
        radial, relaxed, floor = tone_r, RELAXED_LONGITUDINAL_KPA[0], tone_ml
    return Synergy(tone_ml, tone_r, bend, centre, width, radial, relaxed, floor, rise_fraction)


def reaching_programme(rng: np.random.Generator, trunk: ElephantTrunk, intended: str,
                       duration_s: float, progress_profile: str = "minimum_jerk",
                       bend_scale: float = 1.0, bump_width_scale: float = 1.0,
                       rise_fraction: float = RISE_FRACTION) -> np.ndarray:
    """One trial's force programme: control samples (n_ctrl, 9, 3) = (dF_L, F_mL, F_R) at
    CONTROL_HZ, drawn from ``rng`` as described in the module docstring; ``intended`` is
    "B" or "BE"."""
    synergy = draw_synergy(rng, intended, bend_scale, bump_width_scale, rise_fraction)
    if progress_profile == "minimum_jerk":
        return synergy_programme(synergy, trunk, duration_s)
    if progress_profile == "linear":
        return linear_programme(synergy, trunk, duration_s)
    raise InputError(f"progress_profile must be one of {', '.join(PROGRESS_PROFILES)}, got {progress_profile!r}")


def linear_programme(synergy: Synergy, trunk: ElephantTrunk, duration_s: float) -> np.ndarray:
    """The reach of ``synergy`` with blend b(t_j) = t_j / T (Eqs. 15-16's weight) instead of
    minimum jerk: control samples (n_ctrl, 9, 3), n_ctrl = T * CONTROL_HZ.

    The synergy's start (b = 0) and target (b = 1) rows come from
    :func:`synergy_programme` itself; dF_L, F_R and the longitudinal target are affine in b
    there, and F_mL keeps the synergy's floor F_mL >= dF_L / 2 (the ventral rod never pushes)."""
    n = int(round(duration_s * CONTROL_HZ))
    # A programme long enough that its last sample is past the rise: the held target.
    ends = synergy_programme(synergy, trunk, duration_s, n_ctrl=n + int(np.ceil(duration_s * CONTROL_HZ)) + 2)
    start, target = ends[0], ends[-1]
    blend = (np.arange(n) / n)[:, None]
    d_fl = blend * target[:, 0]
    f_ml = np.maximum(start[:, 1] + blend * (target[:, 1] - start[:, 1]), 0.5 * d_fl)
    f_r = start[:, 2] + blend * (target[:, 2] - start[:, 2])
    return np.stack([d_fl, f_ml, f_r], axis=-1)


def generate_reaching_trials(n_trials: int, seed: int, noise_m: float = 0.0, effects=(),
                             trunk: ElephantTrunk | None = None, dorsal_markers: bool = False,
                             duration_range_s=(1.0, 3.0), progress: bool = False,
                             progress_profile: str = "minimum_jerk", bend_scale: float = 1.0,
                             bump_width_scale: float = 1.0, rise_fraction: float = RISE_FRACTION):
    """(DataFrame in the elephant schema, TrialTruth); see the module docstring."""
    if progress_profile not in PROGRESS_PROFILES:
        raise InputError(f"progress_profile must be one of {', '.join(PROGRESS_PROFILES)}, got {progress_profile!r}")
    for name, value in (("bend_scale", bend_scale), ("bump_width_scale", bump_width_scale)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{name} must be > 0, got {value!r}")
    if not (np.isfinite(rise_fraction) and 0 < rise_fraction <= 1):
        raise InputError(f"rise_fraction must be in (0, 1], got {rise_fraction!r}")
    if int(n_trials) != n_trials or n_trials < 1:
        raise InputError(f"n_trials must be a positive integer, got {n_trials!r}")
    if not (np.isfinite(noise_m) and noise_m >= 0):
        raise InputError(f"noise_m must be >= 0, got {noise_m!r}")
    if trunk is not None and effects:
        raise InputError("give effects or a trunk (built with its effects), not both")
    trunk = trunk or ElephantTrunk(effects=effects)
    rng = np.random.default_rng(seed)
    intended = ["B" if k % 3 == 0 else "BE" for k in range(n_trials)]  # 1:2, as in the paper
    durations = [float(np.round(rng.uniform(*duration_range_s), 2)) for _ in range(n_trials)]
    programmes = [reaching_programme(rng, trunk, c, d, progress_profile, bend_scale, bump_width_scale,
                                     rise_fraction)
                  for c, d in zip(intended, durations)]
    n_max = max(p.shape[0] for p in programmes)
    padded = np.stack([np.concatenate([p, np.repeat(p[-1:], n_max - p.shape[0], 0)]) for p in programmes])
    traj = simulate_batch(trunk, padded, n_max / CONTROL_HZ, progress=progress)

    frames, truth = [], TrialTruth([], [], [], intended, durations)
    for k, (p, dur) in enumerate(zip(programmes, durations)):
        n_t = int(round(dur * CONTROL_HZ)) + 1
        pos = traj.positions_m[k, :n_t]
        centres = pos[:, ::5, :].copy()
        if dorsal_markers:
            from trunklab.datagen.elephant.markers import reconstruct_centres, synthesise_dorsal_markers

            markers = synthesise_dorsal_markers(pos, trunk, noise_m=noise_m, rng=rng)
            centres = reconstruct_centres(markers)
        elif noise_m > 0:
            centres = centres + rng.normal(0.0, noise_m, centres.shape)
        ctrl_idx = np.minimum(np.arange(n_t), p.shape[0] - 1)
        truth.t_s.append(traj.t_s[:n_t])
        truth.segment_forces_N.append(p[ctrl_idx])
        truth.positions_m.append(pos)
        label = movement_class(pos[:, ::5, :])
        n_sec = centres.shape[1]
        frames.append(pd.DataFrame({
            "trial": k,
            "movement_class": label,
            "t_s": np.repeat(traj.t_s[:n_t], n_sec),
            "section": np.tile(np.arange(1, n_sec + 1), n_t),
            "x_m": centres[..., 0].ravel(),
            "y_m": centres[..., 1].ravel(),
            "z_m": centres[..., 2].ravel(),
        }))
    return pd.concat(frames, ignore_index=True), truth


def trials_from_frame(frame: pd.DataFrame, min_sections: int = 10) -> dict:
    """Validated per-trial arrays: {trial: (t_s (n_t,), centres (n_t, S, 3), movement_class)}.

    Rejects (InputError) missing columns, NaN, fewer than ``min_sections`` sections, and
    time that does not strictly increase, in file order, within each trial and section.
    """
    missing = [c for c in SCHEMA_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"elephant measurements lack column(s): {', '.join(missing)}")
    values = frame[["t_s", "x_m", "y_m", "z_m"]].to_numpy(dtype=float)
    if not np.all(np.isfinite(values)):
        raise InputError("elephant measurements: t_s/x_m/y_m/z_m contain NaN or inf")
    out = {}
    for trial, g in frame.groupby("trial", sort=True):
        sections = np.unique(g["section"].to_numpy())
        if sections.size < min_sections:
            raise InputError(f"trial {trial}: {sections.size} sections; at least {min_sections} needed")
        series = []
        for sec in sections:
            rows = g[g["section"] == sec]
            t = rows["t_s"].to_numpy(dtype=float)
            if t.size < 2 or np.any(np.diff(t) <= 0):
                raise InputError(f"trial {trial}, section {sec}: t_s must increase strictly")
            series.append((t, rows[["x_m", "y_m", "z_m"]].to_numpy(dtype=float)))
        t0 = series[0][0]
        if any(t.shape != t0.shape or np.any(t != t0) for t, _ in series):
            raise InputError(f"trial {trial}: every section must be sampled at the same t_s")
        centres = np.stack([xyz for _, xyz in series], axis=1)
        out[int(trial)] = (t0, centres, str(g["movement_class"].iloc[0]))
    return out
