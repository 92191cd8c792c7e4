"""TRC files (OpenSim's tab-separated marker trajectories), parsed as plain text.

Contract: :func:`read_trc(path)` returns a :class:`~.recording.LabRecording` with markers only.
The file is: a ``PathFileType`` line; a line of header names (``DataRate``, ``NumFrames``,
``NumMarkers``, ``Units``, ...) and a line of their values; a line ``Frame# Time name1 ...``
with each marker name above its X column; a line ``X1 Y1 Z1 ...``; then one row per frame.
An empty field is a marker not seen (NaN). Frames are placed by their ``Frame#``, so frames
the file skips become NaN frames and are counted in ``dropped_frames``. A row with fewer
coordinates than markers is padded with NaN (OpenSim writes trailing gaps that way). Fewer
rows than ``NumFrames`` is a truncated file; anything else unreadable is an InputError.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.recording import LabRecording, MarkerSet, check_rate


def read_trc(path: str | Path) -> LabRecording:
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="strict").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path.name}: not a readable TRC file ({type(exc).__name__})") from None
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise InputError(f"{path.name}: not a TRC file (no PathFileType header)")
    keys = [k.strip() for k in lines[1].split("\t")]
    values = [v.strip() for v in lines[2].split("\t")]
    header = dict(zip(keys, values))
    try:
        rate = check_rate(float(header["DataRate"]), path.name, "marker")
        n_frames = int(float(header["NumFrames"]))
        n_markers = int(float(header["NumMarkers"]))
    except (KeyError, ValueError):
        raise InputError(f"{path.name}: TRC header lacks DataRate, NumFrames or NumMarkers") from None
    names_row = lines[3].split("\t")
    if len(names_row) < 2 or names_row[0].strip() != "Frame#":
        raise InputError(f"{path.name}: TRC line 4 must start with Frame# and Time")
    labels = [n.strip() for n in names_row[2:] if n.strip()]
    if len(labels) != n_markers:
        raise InputError(f"{path.name}: TRC header says {n_markers} markers, line 4 names {len(labels)}")
    rows = [ln for ln in lines[5:] if ln.strip()]
    frames, times, coords = [], [], []
    for number, line in enumerate(rows, start=6):
        fields = line.split("\t")
        try:
            frames.append(int(float(fields[0])))
            times.append(float(fields[1]))
            xyz = [float(f) if f.strip() else np.nan for f in fields[2:2 + 3 * n_markers]]
        except (ValueError, IndexError):
            raise InputError(f"{path.name}: TRC row {number} is not numbers") from None
        coords.append(xyz + [np.nan] * (3 * n_markers - len(xyz)))
    if not frames:
        raise InputError(f"{path.name}: the TRC file has no frames")
    frames_arr = np.asarray(frames)
    if np.any(np.diff(frames_arr) <= 0):
        raise InputError(f"{path.name}: TRC frame numbers do not increase")
    span = int(frames_arr[-1] - frames_arr[0]) + 1
    if span < n_frames:
        raise InputError(f"{path.name}: truncated TRC file ({span} of {n_frames} frames present)")
    positions = np.full((span, n_markers, 3), np.nan)
    positions[frames_arr - frames_arr[0]] = np.asarray(coords).reshape(len(frames), n_markers, 3)
    dropped = span - len(frames)
    notes = (f"{dropped} frame(s) missing from the frame numbers",) if dropped else ()
    markers = MarkerSet(tuple(labels), positions, rate, header.get("Units") or None,
                        start_s=float(times[0]))
    return LabRecording(path.name, "trc", {}, markers, dropped_frames=dropped, notes=notes)
