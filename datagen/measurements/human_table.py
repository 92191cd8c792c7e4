"""Loader for human summary tables (the columns of seed 000's Table 2) with consistency flags.

Each row gives, for one subject and force level, the step-response parameters identified
from the measured response: overshoot d0, stiffness K, mass M, natural and damped
frequencies and the damping ratio. These are linked by closed forms, so a row can be checked
against itself (REFERENCE.md: Table 2 is not internally consistent everywhere):

- damped frequency: f_d = f_n * sqrt(1 - zeta^2) (viscous SDOF);
- natural frequency: f_n = sqrt(K / M) / (2 pi);
- static stiffness: K = F_max / d0 is how the paper computes K (its "effective parameters are
  calculated from the maximum measured displacement d0 and the associated maximum force").

``load_human_table`` returns the validated frame plus one :class:`RowCheck` per row; a row
that fails a check beyond ``tolerance`` is flagged, and the diagnosis does not fit it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.schemas import HUMAN_TABLE
from trunklab.datagen.measurements.tables import check_table, read_table

KIND = HUMAN_TABLE.kind
# Beyond these a column is in other units (see _check_units).
MAX_TRUNK_FREQUENCY_HZ = 10.0
MAX_EFFECTIVE_MASS_KG = 200.0


@dataclass(frozen=True)
class RowCheck:
    """Relative mismatch of each closed-form relation in one table row."""

    subject: str
    force_max_N: float
    damped_vs_natural: float  # |f_d - f_n sqrt(1-zeta^2)| / f_d
    natural_vs_stiffness_mass: float  # |f_n - sqrt(K/M)/2pi| / f_n
    stiffness_vs_force_overshoot: float  # |K - F/d0| / K
    mass_frequency_vs_damped: float  # |f_d - sqrt(K/M)/2pi| / f_d
    tolerance: float

    @property
    def failures(self) -> list[str]:
        named = {
            "f_d != f_n*sqrt(1-zeta^2)": self.damped_vs_natural,
            "f_n != sqrt(K/M)/(2 pi)": self.natural_vs_stiffness_mass,
            "K != F_max/d0": self.stiffness_vs_force_overshoot,
        }
        return [f"{name} by {value:.1%}" for name, value in named.items() if value > self.tolerance]

    @property
    def consistent(self) -> bool:
        return not self.failures

    @property
    def usable(self) -> bool:
        """The measured quantities (F, d0, f_d, zeta) agree with each other and with K.

        f_n = sqrt(K/M)/2pi involves only derived columns; failing it alone flags the
        printed M, not the measurement, so the row is still fitted.
        """
        return max(self.damped_vs_natural, self.stiffness_vs_force_overshoot) <= self.tolerance

    @property
    def mass_from_damped_frequency(self) -> float:
        """|f_d - sqrt(K/M)/2pi| / f_d: small when M was computed as K / omega_d^2."""
        return self.mass_frequency_vs_damped


def load_human_table(path: str | Path, tolerance: float = 0.03) -> tuple[pd.DataFrame, list[RowCheck]]:
    """The validated table and the consistency check of each row."""
    return human_table_from_frame(read_table(path), tolerance)


def human_table_from_frame(frame: pd.DataFrame, tolerance: float = 0.03):
    frame = check_table(frame, HUMAN_TABLE)
    _check_units(frame)
    _check_unique_rows(frame)
    checks = [check_row(row, tolerance) for _, row in frame.iterrows()]
    return frame.reset_index(drop=True), checks


def check_row(row: pd.Series, tolerance: float) -> RowCheck:
    f_n, f_d = row["wn_Hz"], row["wd_Hz"]
    zeta, k, m = row["damping_ratio"], row["K_N_per_m"], row["M_kg"]
    d0_m = row["overshoot_d0_mm"] * 1e-3
    return RowCheck(
        subject=str(row["subject"]),
        force_max_N=float(row["force_max_N"]),
        damped_vs_natural=float(abs(f_d - f_n * np.sqrt(1 - zeta**2)) / f_d),
        natural_vs_stiffness_mass=float(abs(f_n - np.sqrt(k / m) / (2 * np.pi)) / f_n),
        stiffness_vs_force_overshoot=float(abs(k - row["force_max_N"] / d0_m) / k),
        mass_frequency_vs_damped=float(abs(f_d - np.sqrt(k / m) / (2 * np.pi)) / f_d),
        tolerance=tolerance,
    )


def _check_units(frame: pd.DataFrame) -> None:
    d0 = frame["overshoot_d0_mm"].to_numpy(float)
    if np.all(d0 < 0.5):
        raise InputError(f"{KIND}: overshoot_d0_mm looks like metres (max {d0.max():g}); multiply by 1000")
    zeta = frame["damping_ratio"].to_numpy(float)
    if np.any((zeta <= 0) | (zeta >= 1)):
        raise InputError(f"{KIND}: damping_ratio must lie in (0, 1) for an underdamped response")
    for column in ("force_max_N", "K_N_per_m", "M_kg", "wn_Hz",
                   "wd_Hz"):
        if np.any(frame[column].to_numpy(float) <= 0):
            raise InputError(f"{KIND}: {column} must be positive")
    k = frame["K_N_per_m"].to_numpy(float)
    if np.all(k < 100):
        raise InputError(f"{KIND}: K_N_per_m looks like N/mm (max {k.max():g}); multiply by 1000")
    # Trunks ring at 2-4 Hz and weigh tens of kg: a frequency 2 pi too high is rad/s, a mass
    # 1000 times too high is grams (seed 000 Table 2: 2.0-3.8 Hz, 8.6-15.5 kg).
    for column in ("wn_Hz", "wd_Hz"):
        f = frame[column].to_numpy(float)
        if np.median(f) > MAX_TRUNK_FREQUENCY_HZ:
            raise InputError(f"{KIND}: {column} looks like rad/s (median {np.median(f):g}); "
                             f"a trunk rings at 2-4 Hz: divide by 2 pi")
    m = frame["M_kg"].to_numpy(float)
    if np.median(m) > MAX_EFFECTIVE_MASS_KG:
        raise InputError(f"{KIND}: M_kg looks like grams (median {np.median(m):g}); divide by 1000")
    f_max = frame["force_max_N"].to_numpy(float)
    if np.all(f_max < 1.0):
        raise InputError(f"{KIND}: force_max_N looks like kilonewtons (max {f_max.max():g}); multiply by 1000")
    # K = F_max / d0 defines K (module docstring): rounding moves it by percent, a factor of
    # 3 or more in every row is d0, K or F in other units (d0 in cm gives 10).
    ratio = k * frame["overshoot_d0_mm"].to_numpy(float) * 1e-3 / f_max
    if np.all((ratio < 1 / 3) | (ratio > 3)):
        raise InputError(f"{KIND}: K_N_per_m * overshoot_d0_mm / force_max_N is {np.median(ratio):.3g} "
                         "(median) where it should be 1; is d0, K or the force in other units?")


def _check_unique_rows(frame: pd.DataFrame) -> None:
    # A row given twice would be scored twice: one subject and force level, one row.
    repeated = frame.duplicated(subset=["subject", "force_max_N"], keep="first")
    if repeated.any():
        i = int(np.flatnonzero(repeated.to_numpy())[0])
        first = int(np.flatnonzero(((frame["subject"] == frame.loc[i, "subject"])
                                    & (frame["force_max_N"] == frame.loc[i, "force_max_N"])).to_numpy())[0])
        same = "repeats" if frame.iloc[i].equals(frame.iloc[first]) else "gives a second set of values for"
        raise InputError(f"{KIND}: row {i + 2} {same} {frame.loc[i, 'subject']} at "
                         f"{frame.loc[i, 'force_max_N']:g} N (row {first + 2}); one row per subject and force level")
