"""Reading a measurement table from CSV or Parquet and checking it against its schema.

``read_table(path)`` returns a pandas DataFrame (CSV through pyarrow's reader, so a file of
tens of MB reads in seconds). A file of more than :data:`LONG_INPUT_BYTES` shows progress on
each long step on a terminal (``progress``): the bytes read, then :func:`steps_bar` for the
loaders' per-trial checks. ``check_table(frame, schema)`` raises an
:class:`~trunklab.datagen.errors.InputError` with one line naming the field for missing columns,
non-numeric or NaN values, and time that does not increase within a trial. These checks are
shared by every loader; kind-specific checks (units, sampling) live in the loaders.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.schemas import TableSchema
from trunklab.datagen.progress import progress_bar

# Files above this size take a second or more to read and check: they show progress.
LONG_INPUT_BYTES = 8_000_000


def read_table(path: str | Path, progress: bool = True) -> pd.DataFrame:
    """The table in a ``.csv`` or ``.parquet`` file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"measurements: no such file {str(path)!r}")
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            return _read_csv(path, progress and path.stat().st_size > LONG_INPUT_BYTES)
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
    except (ValueError, OSError, UnicodeDecodeError) as exc:
        raise InputError(f"measurements: cannot read {path.name}: {exc}".splitlines()[0]) from None
    raise InputError(f"measurements: {path.name}: expected a .csv or .parquet file")


class _CountingReader(io.RawIOBase):
    """A binary file that advances a progress bar by the bytes pyarrow reads from it."""

    def __init__(self, handle, bar) -> None:
        self._handle, self._bar = handle, bar

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = self._handle.readinto(buffer)
        self._bar.update(n or 0)
        return n


def steps_bar(items, enabled: bool, desc: str):
    """A bar over a loader's per-trial checks (drawn only on a terminal, see progress.py)."""
    return progress_bar(items, enabled=enabled, desc=desc, unit="trial", leave=False)


def is_long(frame: pd.DataFrame) -> bool:
    """Whether checking ``frame`` is a long step (about what a LONG_INPUT_BYTES file holds)."""
    return len(frame) > LONG_INPUT_BYTES // 60


def table_columns(path: str | Path) -> list[str]:
    """The column names of a measurement file, from its header or footer alone (the same
    refusals as :func:`read_table`)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"measurements: no such file {str(path)!r}")
    if path.suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise InputError(f"measurements: {path.name}: expected a .csv or .parquet file")
    try:
        if path.suffix.lower() in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            return list(pq.read_schema(path).names)
        from pyarrow import csv

        with csv.open_csv(path, read_options=csv.ReadOptions(block_size=1 << 16)) as reader:
            return list(reader.schema.names)
    except (ValueError, OSError, UnicodeDecodeError) as exc:
        raise InputError(f"measurements: cannot read {path.name}: {exc}".splitlines()[0]) from None


def _read_csv(path: Path, progress: bool = False) -> pd.DataFrame:
    # pyarrow's multithreaded reader: a 60 MB file in about a second, where pandas' took tens.
    import pyarrow as pa
    from pyarrow import csv

    if progress:
        size = path.stat().st_size
        with open(path, "rb") as handle, progress_bar(
                total=size, enabled=True, desc=f"reading {path.name} ({size / 1e6:.0f} MB)",
                unit="B", unit_scale=True, leave=False) as bar:
            table = csv.read_csv(_CountingReader(handle, bar))
    else:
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
