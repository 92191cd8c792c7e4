"""Choosing the reader for a lab file by its extension.

Contract: :func:`read_lab_file(path, layout)` reads ``.c3d`` (ezc3d), ``.trc`` (plain text),
``.mat`` (scipy.io or h5py) and ``.csv``/``.tsv``/``.txt`` (the lab's own columns) into a
:class:`~.recording.LabRecording`; any other extension, or a file that is not there, is an
InputError.
"""

from __future__ import annotations

from pathlib import Path

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.recording import LabRecording

SUFFIXES = (".c3d", ".trc", ".mat", ".csv", ".tsv", ".txt")


def read_lab_file(path: str | Path, layout) -> LabRecording:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"measurements: no such file {str(path)!r}")
    if path.stat().st_size == 0:
        raise InputError(f"{path.name}: the file is empty")
    suffix = Path(path).suffix.lower()
    if suffix == ".c3d":
        from trunklab.datagen.measurements.lab.c3d import read_c3d

        return read_c3d(path)
    if suffix == ".trc":
        from trunklab.datagen.measurements.lab.trc import read_trc

        return read_trc(path)
    if suffix == ".mat":
        from trunklab.datagen.measurements.lab.matlab import read_matlab

        return read_matlab(path, layout)
    if suffix in (".csv", ".tsv", ".txt"):
        from trunklab.datagen.measurements.lab.table import read_lab_csv

        return read_lab_csv(path, layout)
    raise InputError(f"{Path(path).name}: expected one of {', '.join(SUFFIXES)} with --map")
