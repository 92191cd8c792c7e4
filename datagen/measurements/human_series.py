"""Loader for human trunk step-response time series (docs/diagnosis.md schema, one row per sample).

``load_human_series(path)`` validates the file and returns a :class:`HumanSeries`: one
:class:`HumanTrial` per ``(subject, trial)`` with SI arrays (displacement in metres). The
measured ``force_N`` is kept sample for sample because it is the model's input.

Unit checks (why): a T8 harness push of tens of newtons moves the trunk by millimetres to
centimetres. Published trunk stiffnesses lie between about 1 and 50 N/mm (Moorhouse &
Granata 2005; Gardner-Morse & Stokes 2001; seed 000 Table 2), so the peak compliance
max|d| / F_max lies within about 0.01-2 mm/N. A value 1000 times smaller is displacement
written in metres; it is reported as an error that says so, never fitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.plausibility import check_push_sign, check_time_units
from trunklab.datagen.measurements.schemas import HUMAN_SERIES
from trunklab.datagen.measurements.tables import (
    check_table,
    check_time_increasing,
    check_uniform_sampling,
    is_long,
    read_table,
    steps_bar,
)

KIND = HUMAN_SERIES.kind
# Plausible peak compliance of the trunk at T8, mm per N (see the module docstring).
COMPLIANCE_RANGE_MM_PER_N = (0.01, 2.0)


@dataclass(frozen=True, eq=False)
class HumanTrial:
    """One step-response record at T8, in SI units."""

    subject: str
    trial: str
    age_y: float
    mass_kg: float
    height_cm: float
    force_max_N: float
    t_s: np.ndarray
    force_N: np.ndarray
    displacement_m: np.ndarray

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])

    @property
    def n_samples(self) -> int:
        return int(self.t_s.size)


@dataclass(frozen=True, eq=False)
class HumanSeries:
    """All trials of a file, sorted by subject then force level; ``warnings`` for the user."""

    trials: tuple[HumanTrial, ...]
    warnings: tuple[str, ...] = field(default=())

    @property
    def subjects(self) -> list[str]:
        return sorted({t.subject for t in self.trials})


def load_human_series(path: str | Path, progress: bool = True) -> HumanSeries:
    """Validated human time series from a CSV or Parquet file (progress: tables.py)."""
    return human_series_from_frame(read_table(path, progress), progress)


def human_series_from_frame(frame: pd.DataFrame, progress: bool = False) -> HumanSeries:
    frame = check_table(frame, HUMAN_SERIES)
    trials: list[HumanTrial] = []
    warnings: list[str] = []
    groups = frame.groupby(["subject", "trial"], sort=False)
    for (subject, trial), rows in steps_bar(groups, progress and is_long(frame), f"checking {KIND}"):
        label = f"{subject}/{trial}"
        rows = rows.sort_index()
        t = rows["t_s"].to_numpy(float)
        check_time_increasing(t, KIND, label)
        check_uniform_sampling(t, KIND, label)
        check_time_units(t, KIND, label)
        constants = {}
        for column in ("age_y", "mass_kg", "height_cm", "force_max_N"):
            values = rows[column].to_numpy(float)
            if np.ptp(values) > 1e-9 * max(1.0, abs(values[0])):
                raise InputError(f"{KIND}: {column} changes within trial {label}")
            constants[column] = float(values[0])
        _check_subject_units(constants, label)
        force = rows["force_N"].to_numpy(float)
        disp_mm = rows["displacement_mm"].to_numpy(float)
        check_push_sign(force, KIND, label)
        _check_response_units(force, disp_mm, constants["force_max_N"], label, warnings)
        trials.append(
            HumanTrial(
                subject=str(subject), trial=str(trial), t_s=t - t[0],
                force_N=force, displacement_m=disp_mm * 1e-3, **constants,
            )
        )
    trials.sort(key=lambda tr: (tr.subject, tr.force_max_N, tr.trial))
    return HumanSeries(trials=tuple(trials), warnings=tuple(warnings))


def _check_subject_units(constants: dict, label: str) -> None:
    height, mass, fmax = constants["height_cm"], constants["mass_kg"], constants["force_max_N"]
    if 0.5 < height < 2.5:
        raise InputError(f"{KIND}: height_cm = {height} in trial {label} looks like metres")
    if not 100.0 <= height <= 230.0:
        raise InputError(f"{KIND}: height_cm = {height} in trial {label} is not a human height")
    if not 20.0 <= mass <= 250.0:
        raise InputError(f"{KIND}: mass_kg = {mass} in trial {label} is not a human mass")
    if 0 < fmax < 1.0:
        raise InputError(f"{KIND}: force_max_N = {fmax} in trial {label} looks like kilonewtons")
    if fmax <= 0:
        raise InputError(f"{KIND}: force_max_N must be positive in trial {label}")


def _check_response_units(force, disp_mm, fmax, label, warnings) -> None:
    peak_force = float(np.max(np.abs(force)))
    if peak_force < 0.01 * fmax:
        raise InputError(
            f"{KIND}: force_N in trial {label} peaks at {peak_force:g}, far below force_max_N "
            f"{fmax:g}; kilonewtons?"
        )
    compliance = float(np.max(np.abs(disp_mm))) / max(peak_force, 1e-12)
    lo, hi = COMPLIANCE_RANGE_MM_PER_N
    if compliance < lo / 20:
        raise InputError(
            f"{KIND}: displacement_mm in trial {label} looks like metres "
            f"(peak {np.max(np.abs(disp_mm)):.4g} for {peak_force:.0f} N); multiply by 1000"
        )
    if compliance > hi * 20:
        raise InputError(
            f"{KIND}: displacement_mm in trial {label} looks like micrometres or wrong "
            f"(peak {np.max(np.abs(disp_mm)):.4g} mm for {peak_force:.0f} N)"
        )
    if not lo <= compliance <= hi:
        warnings.append(
            f"trial {label}: peak compliance {compliance:.3g} mm/N is outside the usual "
            f"{lo}-{hi} mm/N of a human trunk"
        )
    if abs(peak_force - fmax) > 0.25 * fmax:
        warnings.append(
            f"trial {label}: peak measured force {peak_force:.1f} N differs from force_max_N {fmax:g}"
        )
