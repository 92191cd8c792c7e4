"""MATLAB ``.mat`` files: v5/v7 with scipy.io, v7.3 (HDF5) with h5py.

Contract: :func:`read_matlab(path, layout)` returns a :class:`~.recording.LabRecording` in
which every numeric vector of the file is an analog channel and every ``(n, 3)`` matrix a
marker, named by its variable path (``force``, ``trial1.laser``: struct fields joined by
dots). A MAT file says neither rate nor units, so ``layout`` (the map's ``[file]`` table)
gives ``rate_hz`` or ``time`` (the variable holding the time stamps, with ``time_unit``);
units come from the map's channel entries. Vectors and marker matrices must all share the
time base's length; others are ignored with a note. v7.3 files store arrays transposed
(MATLAB is column-major); they are transposed back so both versions read alike.

Why these libraries: scipy.io is the reference reader of v4-v7 files; v7.3 files are HDF5
and h5py is the maintained HDF5 binding; neither format is parsed by hand.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.recording import AnalogChannel, LabRecording, MarkerSet
from trunklab.datagen.measurements.lab.sampling import rate_from_map, uniform_from_times
from trunklab.datagen.measurements.lab.units import si_factor


def read_matlab(path: str | Path, layout) -> LabRecording:
    path = Path(path)
    variables = _read_hdf5(path) if _is_hdf5(path) else _read_v5(path)
    if not variables:
        raise InputError(f"{path.name}: the MAT file holds no numeric arrays")
    return recording_from_arrays(variables, layout, path.name, "mat")


def recording_from_arrays(variables: dict[str, np.ndarray], layout, source: str,
                          fmt: str, units: dict[str, str] | None = None) -> LabRecording:
    """Channels and markers from named arrays on one time base (MAT variables, CSV columns)."""
    units = units or {}
    start, rate, index, n_grid, time_name = _time_base(variables, layout, source)
    analogs, labels, tracks, notes = {}, [], [], []
    for name, array in variables.items():
        if name == time_name:
            continue
        if array.ndim == 1 and array.size == index.size:
            values = np.full(n_grid, np.nan)
            values[index] = array
            analogs[name] = AnalogChannel(name, values, rate, units.get(name), start)
        elif array.ndim == 2 and array.shape == (index.size, 3):
            track = np.full((n_grid, 3), np.nan)
            track[index] = array
            labels.append(name)
            tracks.append(track)
        else:
            notes.append(f"{name} {array.shape} is neither a channel nor a marker on the time base")
    markers = None
    if tracks:
        markers = MarkerSet(tuple(labels), np.stack(tracks, axis=1), rate, layout.marker_unit, start)
    dropped = n_grid - index.size
    if dropped:
        notes.append(f"{dropped} frame(s) missing from the time stamps")
    return LabRecording(source, fmt, analogs, markers, dropped_frames=dropped, notes=tuple(notes))


def _time_base(variables, layout, source):
    if layout.time is not None:
        if layout.time not in variables:
            raise InputError(f"{source}: no time variable {layout.time!r} (the file has "
                             f"{', '.join(sorted(variables)[:12])})")
        factor = si_factor("time", layout.time_unit, f"time {layout.time!r}")
        start, rate, index, n_grid = uniform_from_times(variables[layout.time] * factor, source)
        return start, rate, index, n_grid, layout.time
    if layout.rate_hz is None:
        raise InputError(f"{source}: give [file] rate_hz or time in the map (this format does "
                         "not carry its sampling rate)")
    rate = rate_from_map(layout.rate_hz, source)
    lengths = [a.shape[0] for a in variables.values() if a.ndim in (1, 2)]
    n = max(set(lengths), key=lengths.count)  # the commonest length is the recording's
    return 0.0, rate, np.arange(n), n, None


def _is_hdf5(path: Path) -> bool:
    import h5py

    try:
        return bool(h5py.is_hdf5(str(path)))
    except OSError:
        raise InputError(f"{path.name}: cannot open the file") from None


def _read_v5(path: Path) -> dict[str, np.ndarray]:
    import scipy.io

    try:
        content = scipy.io.loadmat(str(path), simplify_cells=True)
    except (ValueError, TypeError, OSError, NotImplementedError, IndexError, EOFError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{path.name}: not a readable MAT file ({reason})") from None
    out: dict[str, np.ndarray] = {}
    _flatten({k: v for k, v in content.items() if not k.startswith("__")}, "", out)
    return out


def _flatten(node, prefix: str, out: dict) -> None:
    if isinstance(node, dict):
        for key, value in node.items():
            _flatten(value, f"{prefix}{key}" if not prefix else f"{prefix}.{key}", out)
        return
    array = np.asarray(node)
    if array.dtype.kind in "iuf" and array.size > 1:
        array = array.astype(float)
        out[prefix] = array.ravel() if 1 in array.shape and array.ndim == 2 else array


def _read_hdf5(path: Path) -> dict[str, np.ndarray]:
    import h5py

    out: dict[str, np.ndarray] = {}
    try:
        with h5py.File(str(path), "r") as handle:
            def visit(name, obj):
                if not isinstance(obj, h5py.Dataset) or name.startswith("#refs#"):
                    return
                if obj.attrs.get("MATLAB_class", b"double") in (b"char", b"cell", b"struct"):
                    return
                array = np.asarray(obj[()])
                if array.dtype.kind in "iuf" and array.size > 1:
                    _flatten(array.T, name.replace("/", "."), out)  # column-major on disk
            handle.visititems(visit)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"{path.name}: not a readable MAT v7.3 file ({str(exc).splitlines()[0]})") from None
    return out
