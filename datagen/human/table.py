"""Table 2 of seed 000 as data: loading a Table-2-like file and checking its own consistency.

Contract:

- :data:`TABLE2_COLUMNS` are the required columns (units in the names); extra columns are
  ignored. :func:`load_table` reads a CSV or Parquet file and raises :class:`InputError`
  naming the first missing column or the first non-numeric or non-positive value.
- :func:`check_row` compares each row with the relations that define its own columns
  (K = F_max/d0, ω_d = ω_n√(1−ε²)) and returns every disagreement with its size;
  :func:`mass_notes` reports how the printed M relates to K/ω_n² and K/ω_d².
  A row is consistent when every relation holds within :data:`CONSISTENCY_TOLERANCE`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datasets import EXPERIMENTAL_DIR

TABLE2_COLUMNS = ("subject", "force_max_N", "overshoot_d0_mm", "K_N_per_m", "M_kg", "wn_Hz",
                  "wd_Hz", "damping_ratio")
# Printed values carry two to three significant digits (d0 to 0.1 mm is ≈0.5%, ε to 0.01 is
# up to 6% of ε but only ≈1% of √(1−ε²)), so relations that fail by more than 3% cannot be
# blamed on rounding. The paper itself calls agreement within 3% on frequency good.
CONSISTENCY_TOLERANCE = 0.03

SHIPPED_TABLE2 = EXPERIMENTAL_DIR / "human_trunk_table2.csv"


def load_table(path) -> pd.DataFrame:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"table: file {str(path)!r} not found")
    try:
        frame = pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    except Exception as exc:  # any parser failure is a bad file, reported in one line
        raise InputError(f"table: cannot read {path.name}: {type(exc).__name__}") from None
    frame.columns = [str(c).strip() for c in frame.columns]
    for column in TABLE2_COLUMNS:
        if column not in frame.columns:
            raise InputError(f"table: missing column {column!r} (need {', '.join(TABLE2_COLUMNS)})")
    if len(frame) == 0:
        raise InputError("table: no rows")
    frame = frame[list(TABLE2_COLUMNS)].copy()
    frame["subject"] = frame["subject"].astype(str).str.strip()
    for column in TABLE2_COLUMNS[1:]:
        values = pd.to_numeric(frame[column], errors="coerce")
        bad = ~np.isfinite(values) | (values <= 0)
        if column == "damping_ratio":
            bad |= values >= 1
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise InputError(f"table: column {column!r}, row {row + 1}: {frame[column].iloc[row]!r} is not a valid value")
        frame[column] = values.astype(float)
    return frame


def check_row(row) -> list[dict]:
    """Every defining relation the row breaks by more than the tolerance, with its size.

    Only the relations between measured quantities (d0, ω_d, ε) and the columns derived from
    them make a row unusable as a target; the derived mass is checked by :func:`mass_notes`.
    """
    force, d0 = float(row["force_max_N"]), float(row["overshoot_d0_mm"]) / 1000.0
    stiffness = float(row["K_N_per_m"])
    wn, wd, zeta = float(row["wn_Hz"]), float(row["wd_Hz"]), float(row["damping_ratio"])
    relations = (
        ("K_N_per_m", "K = force_max_N / d0", stiffness, force / d0),
        ("wd_Hz", "wd = wn * sqrt(1 - damping_ratio^2)", wd, wn * math.sqrt(1.0 - zeta**2)),
    )
    found = []
    for column, relation, printed, implied in relations:
        disagreement = printed / implied - 1.0
        if abs(disagreement) > CONSISTENCY_TOLERANCE:
            found.append({"column": column, "relation": relation, "printed": printed,
                          "implied": round(implied, 6), "rel_difference": round(disagreement, 6)})
    return found


def mass_notes(row) -> list[dict]:
    """How the printed M compares with K/ω_n² and with K/ω_d² (the paper's P2 rows match the latter)."""
    stiffness, mass = float(row["K_N_per_m"]), float(row["M_kg"])
    notes = []
    for symbol, frequency in (("wn", float(row["wn_Hz"])), ("wd", float(row["wd_Hz"]))):
        implied = stiffness / (2.0 * math.pi * frequency) ** 2
        notes.append({"column": "M_kg", "relation": f"M = K / (2 pi {symbol})^2", "printed": mass,
                      "implied": round(implied, 6), "rel_difference": round(mass / implied - 1.0, 6)})
    return notes
