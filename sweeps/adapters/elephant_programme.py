"""Commanded force programmes and stiffness profiles for elephant sweeps.

Force programme (per sample). The final per-segment forces are the columns
``delta_force_longitudinal_N`` (dorsal minus ventral, ΔF_L), ``mean_force_longitudinal_N``
(F_mL) and ``force_radial_N`` (F_R), nine values each. They come from four sampled scalars:
ΔF_L varies linearly from ``bend_force_base_N`` (segment 1) to ``bend_force_tip_N``
(segment 9), so one sample can bend the whole trunk or mostly its tip; F_mL is
``shortening_force_N`` and F_R is ``radial_force_N`` on every segment. The commanded forces
move from rest (zero) to these final values by the convex combination of seed 001's
Equations 15-16, ``f(t) = f_final · min(1, t / reach_duration_s)``, held at the paper's 100 Hz
control rate, then stay at their final values until ``duration_s``.

Stiffness profile (per row). E(s) = E_region(s) · (1 − g · s / L): the region modulus of the
row's stiffness case (proximal, middle, distal thirds of the arc length, as in the paper's
Table S1 analysis), times the linear gradient law of the ``stiffness_gradient`` effect when the
case applies the sample's gradient g. The same law as the effect, so g = 0.5 halves the tip.
"""

from __future__ import annotations

import numpy as np

N_SEGMENTS = 9
CONTROL_HZ = 100.0  # seed 001 drives its model at 100 Hz


def final_forces(bend_base_N, bend_tip_N, shortening_N, radial_N) -> dict[str, np.ndarray]:
    """Per-sample final force lists, each (n, 9), from the four programme scalars (n,)."""
    frac = np.linspace(0.0, 1.0, N_SEGMENTS)
    bend_base_N, bend_tip_N = np.atleast_1d(bend_base_N), np.atleast_1d(bend_tip_N)
    ones = np.ones(N_SEGMENTS)
    return {
        "delta_force_longitudinal_N": bend_base_N[:, None] + (bend_tip_N - bend_base_N)[:, None] * frac,
        "mean_force_longitudinal_N": np.atleast_1d(shortening_N)[:, None] * ones,
        "force_radial_N": np.atleast_1d(radial_N)[:, None] * ones,
    }


def force_programme(delta_N, mean_N, radial_N, reach_duration_s, duration_s) -> np.ndarray:
    """(n_ctrl, 9, 3) commanded (ΔF_L, F_mL, F_R) at the control instants of [0, duration)."""
    n_ctrl = max(1, int(round(duration_s * CONTROL_HZ)))
    t = np.arange(n_ctrl) / CONTROL_HZ
    weight = np.minimum(1.0, t / reach_duration_s)[:, None, None]
    final = np.stack([np.asarray(delta_N), np.asarray(mean_N), np.asarray(radial_N)], axis=-1)
    return weight * final[None]


def region_of_arc(arc_fraction: np.ndarray) -> np.ndarray:
    """0, 1, 2 for the proximal, middle, distal third (the trunk model's own rule)."""
    return np.minimum((3.0 * np.asarray(arc_fraction)).astype(int), 2)


def modulus_profile(regions_Pa, gradient: float):
    """E(arc length in m) for a trunk of length L, as a callable the trunk model accepts."""
    regions = np.asarray(regions_Pa, dtype=float)

    def youngs_modulus_Pa(arc_m, length_m):
        frac = np.asarray(arc_m) / length_m
        return regions[region_of_arc(frac)] * (1.0 - gradient * frac)

    return youngs_modulus_Pa


def segment_moduli(regions_Pa, gradient: float) -> np.ndarray:
    """E at the mid-arc of each of the nine segments (Pa)."""
    frac = (np.arange(N_SEGMENTS) + 0.5) / N_SEGMENTS
    return np.asarray(regions_Pa, float)[region_of_arc(frac)] * (1.0 - gradient * frac)
