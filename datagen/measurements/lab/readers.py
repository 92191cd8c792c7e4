"""Choosing the reader for a lab file by its extension.

Contract: :func:`read_lab_file(path, layout)` reads ``.c3d`` (ezc3d), ``.trc`` (plain text),
``.mat`` (scipy.io or h5py) and ``.csv``/``.tsv``/``.txt`` (the lab's own columns) into a
:class:`~.recording.LabRecording`; any other extension, or a file that is not there, is an
InputError. :func:`trial_recordings(path, lab_map, warnings)` yields each trial of a map with
the recording it is cut from, each file read once, its reader's notes added to ``warnings``.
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


def trial_recordings(path: str | Path, lab_map, warnings: list[str]):
    """(trial, recording) for each trial of ``lab_map`` (one trial named after the file where
    the map lists none); a trial's ``file`` is relative to ``path``'s folder."""
    from trunklab.datagen.measurements.lab.mapping import TrialMap

    path = Path(path)
    recordings: dict = {}
    for trial in lab_map.trials or (TrialMap(name=path.stem),):
        file = path if trial.file is None else path.parent / trial.file
        if file not in recordings:  # several trials may be cut from one recording
            recordings[file] = read_lab_file(file, lab_map.file)
            warnings += [f"{recordings[file].source}: {n}" for n in recordings[file].notes]
        yield trial, recordings[file]


def trial_window(t, trial, what: str):
    """The samples of times ``t`` inside ``trial``'s time window (the whole recording where the
    map gives none); fewer than 3 is an :class:`InputError` naming the trial and ``what``."""
    lo = t[0] if trial.start_s is None else trial.start_s
    hi = t[-1] if trial.end_s is None else trial.end_s
    keep = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    if keep.sum() < 3:
        raise InputError(f"trial {trial.name}: the window {lo:g}-{hi:g} s holds no {what} "
                         f"(recorded {t[0]:g}-{t[-1]:g} s)")
    return keep
