"""Reading a measurement table from CSV or Parquet and checking it against its schema.

``read_table(path)`` returns a pandas DataFrame (CSV through pyarrow's reader, so a file of
tens of MB reads in seconds); ``check_table(frame, schema)`` raises an
:class:`~trunklab.datagen.errors.InputError` with one line naming the field for missing columns,
non-numeric or NaN values, and time that does not increase within a trial. These checks are
shared by every loader; kind-specific checks (units, sampling) live in the loaders.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.schemas import TableSchema


def read_table(path: str | Path) -> pd.DataFrame:
    """The table in a ``.csv`` or ``.parquet`` file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"measurements: no such file {str(path)!r}")
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            return _read_csv(path)
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
    except (ValueError, OSError, UnicodeDecodeError) as exc:
        raise InputError(f"measurements: cannot read {path.name}: {exc}".splitlines()[0]) from None
    raise InputError(f"measurements: {path.name}: expected a .csv or .parquet file")


def _read_csv(path: Path) -> pd.DataFrame:
    # pyarrow's multithreaded reader: a 60 MB file in about a second, where pandas' took tens.
    import pyarrow as pa
    from pyarrow import csv

    table = csv.read_csv(path)
    for name, kind in zip(table.schema.names, table.schema.types):
        if pa.types.is_binary(kind) or pa.types.is_large_binary(kind):
            # pyarrow keeps undecodable text as bytes; pandas would show b'...' as a subject name
            raise InputError(f"measurements: {path.name}: column {name} is not UTF-8 text; "
                             "save the file as UTF-8")
    return table.to_pandas()


def check_table(frame: pd.DataFrame, schema: TableSchema) -> pd.DataFrame:
    """``frame`` with numeric columns as float, after the schema's checks."""
    missing = [c for c in schema.columns if c not in frame.columns]
    if missing:
        raise InputError(f"{schema.kind}: missing column(s) {', '.join(missing)}")
    if len(frame) == 0:
        raise InputError(f"{schema.kind}: the file has no rows")
    frame = frame.copy()
    for column in schema.numeric:
        if not (pd.api.types.is_numeric_dtype(frame[column]) or pd.api.types.is_object_dtype(frame[column])
                or pd.api.types.is_string_dtype(frame[column])) or pd.api.types.is_bool_dtype(frame[column]):
            # A Parquet timestamp or duration would read as nanoseconds: refuse, never rescale.
            raise InputError(f"{schema.kind}: column {column} is stored as {frame[column].dtype}; "
                             "store it as plain numbers (seconds, metres, newtons)")
        values = pd.to_numeric(frame[column], errors="coerce")
        bad = values.isna() & frame[column].notna()
        if bad.any():
            raise InputError(f"{schema.kind}: column {column} has non-numeric values")
        if values.isna().any():
            raise InputError(
                f"{schema.kind}: column {column} has {int(values.isna().sum())} NaN value(s)"
            )
        if not np.isfinite(values.to_numpy(dtype=float)).all():
            raise InputError(f"{schema.kind}: column {column} has infinite values")
        frame[column] = values.astype(float)
    for column in schema.group_by:
        if frame[column].isna().any():
            raise InputError(f"{schema.kind}: column {column} has empty values")
        frame[column] = frame[column].astype(str)
    return frame


def check_time_increasing(times_s: np.ndarray, kind: str, label: str) -> None:
    """Time must strictly increase within one trial (series, or sections sharing a time)."""
    if times_s.size < 2:
        raise InputError(f"{kind}: trial {label} has fewer than 2 time samples")
    if not np.all(np.diff(times_s) > 0):
        raise InputError(f"{kind}: t_s does not increase in trial {label}")


def check_uniform_sampling(times_s: np.ndarray, kind: str, label: str, rtol: float = 1e-3) -> float:
    """The sampling interval; the models integrate on a fixed step, so it must be uniform."""
    steps = np.diff(times_s)
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) > rtol * dt + 1e-12:
        raise InputError(f"{kind}: t_s is not uniformly sampled in trial {label}")
    return dt
