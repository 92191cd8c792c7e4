"""A lab's own CSV: its column names, its units, one row per sample.

Contract: :func:`read_lab_csv(path, layout)` returns a :class:`~.recording.LabRecording` in
which every numeric column is an analog channel named by its header, and every three
columns ``NAME_X, NAME_Y, NAME_Z`` (separator ``_``, ``.``, ``:`` or a space; either case)
also form marker ``NAME``. A unit written in the header, ``Force (N)`` or ``Laser [mm]``,
becomes the channel's unit; the map's own unit overrides it. The time base is the map's
``[file]`` ``time`` column (with ``time_unit``) or ``rate_hz``, as for MAT files.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.matlab import recording_from_arrays
from trunklab.datagen.measurements.lab.recording import LabRecording

_UNIT_IN_HEADER = re.compile(r"^\s*(.*?)\s*[\(\[]\s*([^\)\]]+?)\s*[\)\]]\s*$")
_AXIS = re.compile(r"^(.*?)[_.: ]([xyzXYZ])$")


def read_lab_csv(path: str | Path, layout) -> LabRecording:
    path = Path(path)
    try:
        frame = pd.read_csv(path, sep=None, engine="python")
    except (ValueError, OSError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path.name}: not a readable CSV file ({str(exc).splitlines()[0]})") from None
    if frame.shape[0] < 2 or frame.shape[1] < 1:
        raise InputError(f"{path.name}: the CSV file has no data rows")
    arrays, units = {}, {}
    for column in frame.columns:
        values = pd.to_numeric(frame[column], errors="coerce")
        if values.notna().sum() == 0:
            continue
        if (values.isna() & frame[column].notna()).any():
            raise InputError(f"{path.name}: column {column!r} has non-numeric values")
        name = str(column).strip()
        arrays[name] = values.to_numpy(float)
        match = _UNIT_IN_HEADER.match(name)
        if match:
            units[name] = match.group(2)
    if not arrays:
        raise InputError(f"{path.name}: the CSV file has no numeric columns")
    markers: dict[str, dict[str, str]] = {}
    for name in arrays:
        match = _AXIS.match(name)
        if match:
            markers.setdefault(match.group(1), {})[match.group(2).lower()] = name
    for marker, axes in markers.items():
        if set(axes) == {"x", "y", "z"} and marker not in arrays:
            arrays[marker] = np.column_stack([arrays[axes[a]] for a in "xyz"])
    return recording_from_arrays(arrays, layout, path.name, "csv", units)

