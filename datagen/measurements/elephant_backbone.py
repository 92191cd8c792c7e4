"""Loader for elephant trunk backbone trajectories (docs/diagnosis.md schema, one row per sample).

Rows are ``trial, movement_class, t_s, section, x_m, y_m, z_m``; ``section`` runs 1-10 from
base to tip and gives the centre of each cross-section. ``load_elephant_backbone`` returns
one :class:`ElephantTrial` per trial with positions shaped ``(n_t, 10, 3)`` in metres.

Unit check (why): the trunk of seed 001 is about 1.85 m long, so consecutive section
centres are about 0.2 m apart. Spacings of hundreds are millimetres written as metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.plausibility import check_backbone_geometry, check_time_units
from trunklab.datagen.measurements.schemas import ELEPHANT_BACKBONE, N_BACKBONE_SECTIONS
from trunklab.datagen.measurements.tables import (
    check_table,
    check_time_increasing,
    check_uniform_sampling,
    is_long,
    read_table,
    steps_bar,
)

KIND = ELEPHANT_BACKBONE.kind


@dataclass(frozen=True, eq=False)
class ElephantTrial:
    """Backbone section centres of one reaching trial."""

    trial: str
    movement_class: str
    t_s: np.ndarray  # (n_t,)
    positions_m: np.ndarray  # (n_t, 10, 3), section 1 (base) first

    @property
    def dt_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])


@dataclass(frozen=True, eq=False)
class ElephantBackbone:
    trials: tuple[ElephantTrial, ...]
    warnings: tuple[str, ...] = field(default=())


def load_elephant_backbone(path: str | Path, progress: bool = True) -> ElephantBackbone:
    """Validated backbone trajectories from a CSV or Parquet file (progress: tables.py)."""
    return elephant_backbone_from_frame(read_table(path, progress), progress)


def elephant_backbone_from_frame(frame: pd.DataFrame, progress: bool = False) -> ElephantBackbone:
    frame = check_table(frame, ELEPHANT_BACKBONE)
    sections = frame["section"].to_numpy(float)
    if np.any(sections != np.round(sections)) or sections.min() < 1 or sections.max() > N_BACKBONE_SECTIONS:
        raise InputError(f"{KIND}: section must be an integer 1..{N_BACKBONE_SECTIONS}")
    frame["section"] = sections.astype(int)
    trials = []
    groups = frame.groupby("trial", sort=False)
    for trial, rows in steps_bar(groups, progress and is_long(frame), f"checking {KIND}"):
        classes = rows["movement_class"].astype(str).unique()
        if len(classes) != 1:
            raise InputError(f"{KIND}: movement_class changes within trial {trial}")
        wide = rows.pivot_table(index="t_s", columns="section", values=["x_m", "y_m", "z_m"])
        if wide.shape[1] != 3 * N_BACKBONE_SECTIONS or wide.isna().any().any():
            raise InputError(f"{KIND}: trial {trial} lacks some section at some time")
        if len(wide) * N_BACKBONE_SECTIONS != len(rows):
            raise InputError(f"{KIND}: trial {trial} repeats a (t_s, section) pair")
        t = wide.index.to_numpy(float)
        order = [t_i for t_i in rows.drop_duplicates("t_s")["t_s"].to_numpy(float)]
        check_time_increasing(np.asarray(order), KIND, str(trial))
        check_uniform_sampling(t, KIND, str(trial))
        pos = np.stack(
            [wide[axis].to_numpy(float) for axis in ("x_m", "y_m", "z_m")], axis=-1
        )  # (n_t, sections, 3)
        _check_units(pos, str(trial))
        check_time_units(t, KIND, str(trial))
        check_backbone_geometry(t, pos, KIND, str(trial))
        trials.append(ElephantTrial(str(trial), str(classes[0]), t - t[0], pos))
    return ElephantBackbone(trials=tuple(trials))


def _check_units(positions_m: np.ndarray, trial: str) -> None:
    with np.errstate(over="ignore", invalid="ignore"):  # a coordinate of 1e300 is for the geometry check
        spacing = np.linalg.norm(np.diff(positions_m, axis=1), axis=-1)
    median = float(np.median(spacing))
    if median > 20.0:
        raise InputError(
            f"{KIND}: section spacing {median:.4g} in trial {trial} looks like millimetres; "
            "x_m, y_m, z_m must be metres"
        )
    if median < 0.002:
        raise InputError(f"{KIND}: section spacing {median:.3g} m in trial {trial} is not a trunk")
