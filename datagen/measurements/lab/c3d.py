"""C3D files (Vicon, Qualisys, Motion Analysis) read with ezc3d.

Contract: :func:`read_c3d(path)` returns a :class:`~.recording.LabRecording` with every analog
channel (label, scaled values, ``ANALOG:RATE``, ``ANALOG:UNITS``) and every 3D point as a
marker (``POINT:RATE``, ``POINT:UNITS``). ezc3d applies the file's analog scale and offset
and turns invalid points (negative residual) into NaN; a point at exactly (0, 0, 0), the
other common way of writing "not seen", is NaN too. A file ezc3d cannot parse, or whose data
stop before the frame count in its header (a truncated copy), is an InputError. ezc3d reads a
truncated file without complaint and rewrites its frame count to what it found, so the count
written in the file's 512-byte header is read here (two 16-bit words, in the byte order the
parameter section names) and compared; that is the only byte-level reading in this module.

Why ezc3d: it is the maintained reader and writer of the format (used by the biomechanics
community through pyomeca and OpenSim's tools), reads all three processor formats (Intel,
DEC, MIPS) and both integer and float data; the format is not parsed by hand here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.recording import (
    AnalogChannel,
    LabRecording,
    MarkerSet,
    check_rate,
)


def read_c3d(path: str | Path) -> LabRecording:
    import ezc3d

    path = Path(path)
    try:
        c3d = ezc3d.c3d(str(path))
    except (OSError, RuntimeError, ValueError, IndexError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{path.name}: not a readable C3D file ({reason})") from None
    params, header, data = c3d["parameters"], c3d["header"], c3d["data"]
    written_frames = _header_frame_count(path)
    found_frames = int(header["points"]["last_frame"]) - int(header["points"]["first_frame"]) + 1
    if written_frames is not None and found_frames < written_frames:
        raise InputError(f"{path.name}: truncated C3D file ({found_frames} of {written_frames} frames present)")
    notes = []
    analogs: dict[str, AnalogChannel] = {}
    n_analog = int(header["analogs"]["size"])
    if n_analog:
        rate = check_rate(header["analogs"]["frame_rate"], path.name, "analog")
        values = np.asarray(data["analogs"], dtype=float)[0]  # (channels, samples)
        expected = int(header["analogs"]["last_frame"]) - int(header["analogs"]["first_frame"]) + 1
        _check_complete(values.shape[-1], expected, path.name, "analog samples")
        labels = _labels(params["ANALOG"], "LABELS", n_analog, "A")
        units = _labels(params["ANALOG"], "UNITS", n_analog, None)
        for k, label in enumerate(labels):
            if label in analogs:
                notes.append(f"analog label {label!r} appears twice; the first is used")
                continue
            analogs[label] = AnalogChannel(label, values[k].copy(), rate, units[k])
    markers = None
    n_points = int(header["points"]["size"])
    if n_points:
        rate = check_rate(header["points"]["frame_rate"], path.name, "point")
        points = np.asarray(data["points"], dtype=float)[:3]  # (3, markers, frames)
        expected = int(header["points"]["last_frame"]) - int(header["points"]["first_frame"]) + 1
        _check_complete(points.shape[-1], expected, path.name, "point frames")
        positions = np.transpose(points, (2, 1, 0)).copy()
        residuals = np.asarray(data["meta_points"]["residuals"], dtype=float)[0].T
        positions[residuals < 0] = np.nan
        positions[np.all(positions == 0.0, axis=-1)] = np.nan
        labels = _labels(params["POINT"], "LABELS", n_points, "P")
        unit_list = _labels(params["POINT"], "UNITS", 1, None)
        markers = MarkerSet(tuple(labels), positions, rate, unit_list[0])
    if not analogs and markers is None:
        raise InputError(f"{path.name}: the C3D file holds neither analog channels nor points")
    return LabRecording(str(path.name), "c3d", analogs, markers, notes=tuple(notes))


def _labels(group: dict, name: str, count: int, prefix: str | None) -> list:
    raw = list(group.get(name, {}).get("value", []) or [])
    # Long setups continue labels in LABELS2, LABELS3, ... (the format's 255-entry limit).
    k = 2
    while len(raw) < count and f"{name}{k}" in group:
        raw += list(group[f"{name}{k}"]["value"])
        k += 1
    out = [str(v).strip() or None for v in raw[:count]]
    while len(out) < count:
        out.append(f"{prefix}{len(out) + 1}" if prefix else None)
    return out


def _header_frame_count(path: Path) -> int | None:
    """Frames the header says were written; ``None`` where it cannot say (over 65535 frames)."""
    import struct

    with open(path, "rb") as raw:
        head = raw.read(512)
        if len(head) < 512:
            return None
        raw.seek((head[0] - 1) * 512 + 3)
        processor = raw.read(1)
    order = ">" if processor == bytes([86]) else "<"  # 86: MIPS, big-endian; Intel, DEC: little
    first, last = struct.unpack(order + "HH", head[6:10])
    if last == 0xFFFF or last < first:
        return None
    return last - first + 1


def _check_complete(found: int, expected: int, name: str, what: str) -> None:
    if found < expected:
        raise InputError(f"{name}: truncated C3D file ({found} of {expected} {what} present)")
