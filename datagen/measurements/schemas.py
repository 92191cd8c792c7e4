"""Measurement file schemas: the columns each kind of file must carry, with their units.

A schema is data: the required column names (units in the names), which of them are
numeric, and which columns group the rows into trials. Loaders check a table against its
schema and turn it into SI arrays; nothing else in the kit reads measurement files.
Unknown extra columns are allowed and ignored (docs/diagnosis.md, "Measurement files").
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TableSchema:
    """Required columns of one kind of measurement file."""

    kind: str
    columns: tuple[str, ...]
    numeric: tuple[str, ...]
    group_by: tuple[str, ...] = ()
    time_column: str | None = None


HUMAN_SERIES = TableSchema(
    kind="human time series",
    columns=(
        "subject", "trial", "age_y", "mass_kg", "height_cm", "force_max_N",
        "t_s", "force_N", "displacement_mm",
    ),
    numeric=("age_y", "mass_kg", "height_cm", "force_max_N", "t_s", "force_N", "displacement_mm"),
    group_by=("subject", "trial"),
    time_column="t_s",
)

# The columns of datasets/experimental/human_trunk_table2.csv (seed 000, Table 2): one row
# per subject and force level with the step-response parameters identified from it.
HUMAN_TABLE = TableSchema(
    kind="human summary table",
    columns=(
        "subject", "force_max_N", "overshoot_d0_mm", "K_N_per_m", "M_kg", "wn_Hz", "wd_Hz",
        "damping_ratio",
    ),
    numeric=("force_max_N", "overshoot_d0_mm", "K_N_per_m", "M_kg", "wn_Hz", "wd_Hz", "damping_ratio"),
    group_by=("subject",),
)

ELEPHANT_BACKBONE = TableSchema(
    kind="elephant backbone",
    columns=("trial", "movement_class", "t_s", "section", "x_m", "y_m", "z_m"),
    numeric=("t_s", "section", "x_m", "y_m", "z_m"),
    group_by=("trial",),
    time_column="t_s",
)

# Sections of the backbone file run 1..10 from base to tip (docs/diagnosis.md).
N_BACKBONE_SECTIONS = 10
