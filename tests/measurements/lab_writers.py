"""Lab files written the way the labs' own tools write them, for the lab-reader tests.

Nothing here imports trunklab: C3D files are written with ezc3d (analog channels with
``ANALOG:UNITS`` and ``ANALOG:RATE``, points with ``POINT:UNITS``, a lost point as NaN with a
negative residual, which is how the format marks it), TRC files as OpenSim writes them (tab
separated, an empty field for a lost marker, a skipped ``Frame#`` for a dropped frame), MAT
v5 with ``scipy.io.savemat`` and MAT v7.3 as MATLAB does (HDF5 behind a 512-byte header,
arrays stored column-major, i.e. transposed, with their ``MATLAB_class``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_c3d(path, analogs=None, analog_rate=None, markers=None, point_rate=100.0, point_unit="mm"):
    """``analogs``: {label: (values (n,), unit)}; ``markers``: {label: (n_frames, 3)} with NaN gaps."""
    import ezc3d

    c3d = ezc3d.c3d()
    analogs = analogs or {}
    markers = markers or {}
    if markers:
        n_frames = len(next(iter(markers.values())))
    else:
        n_analog = len(next(iter(analogs.values()))[0])
        n_frames = int(round(n_analog * point_rate / analog_rate))
    c3d["parameters"]["POINT"]["RATE"]["value"] = [point_rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(markers)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = [point_unit]
    points = np.zeros((4, len(markers), n_frames))
    residuals = np.zeros((1, len(markers), n_frames))
    for k, xyz in enumerate(markers.values()):
        xyz = np.asarray(xyz, float)
        points[:3, k, :] = xyz.T
        points[3, k, :] = 1.0
        residuals[0, k, np.any(~np.isfinite(xyz), axis=1)] = -1.0
    c3d["data"]["points"] = points
    if markers:
        c3d["data"]["meta_points"]["residuals"] = residuals
    if analogs:
        c3d["parameters"]["ANALOG"]["RATE"]["value"] = [analog_rate]
        c3d["parameters"]["ANALOG"]["LABELS"]["value"] = tuple(analogs)
        c3d["parameters"]["ANALOG"]["UNITS"]["value"] = [unit for _, unit in analogs.values()]
        values = np.stack([np.asarray(v, float) for v, _ in analogs.values()])
        c3d["data"]["analogs"] = values[None, :, :]
    c3d.write(str(path))
    return Path(path)


def write_trc(path, markers: dict, rate: float, unit: str = "mm", dropped=()):
    """``markers``: {label: (n, 3)}; frames in ``dropped`` (0-based) are left out of the file."""
    labels = list(markers)
    n = len(next(iter(markers.values())))
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{Path(path).name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate:g}\t{rate:g}\t{n}\t{len(labels)}\t{unit}\t{rate:g}\t1\t{n}",
             "Frame#\tTime\t" + "\t".join(f"{name}\t\t" for name in labels),
             "\t\t" + "\t".join(f"X{k + 1}\tY{k + 1}\tZ{k + 1}" for k in range(len(labels))),
             ""]
    for i in range(n):
        if i in dropped:
            continue
        fields = [str(i + 1), f"{i / rate:.6f}"]
        for name in labels:
            xyz = markers[name][i]
            fields += ["" if not np.isfinite(v) else repr(float(v)) for v in xyz]
        lines.append("\t".join(fields))
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Path(path)


def write_mat_v5(path, variables: dict):
    import scipy.io

    scipy.io.savemat(str(path), variables)
    return Path(path)


def write_mat_v73(path, variables: dict):
    """Nested dicts become groups (MATLAB structs); arrays are written transposed."""
    import h5py

    with h5py.File(str(path), "w", userblock_size=512) as handle:
        def put(group, name, value):
            if isinstance(value, dict):
                sub = group.create_group(name)
                sub.attrs["MATLAB_class"] = np.bytes_("struct")
                for key, inner in value.items():
                    put(sub, key, inner)
                return
            array = np.atleast_2d(np.asarray(value, float))
            if array.shape[0] == 1 and np.asarray(value).ndim == 1:
                array = array.T  # a MATLAB column vector
            ds = group.create_dataset(name, data=array.T)
            ds.attrs["MATLAB_class"] = np.bytes_("double")
        for key, value in variables.items():
            put(handle, key, value)
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Jan  1 00:00:00 2026 HDF5 schema 1.00 ."
    with open(path, "r+b") as raw:
        raw.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")
    return Path(path)


def marker_rings(centres, n_markers=8, noise_m=0.0, rng=None):
    """Markers around each centre in the plane normal to the backbone (radius 8 -> 2.6 cm)."""
    tangent = np.gradient(centres, axis=1)
    tangent /= np.linalg.norm(tangent, axis=-1, keepdims=True)
    e1 = np.array([1.0, 0.0, 0.0]) - tangent[..., :1] * tangent
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(tangent, e1)
    radius = 0.08 - 0.006 * np.arange(10)
    phi = 2 * np.pi * np.arange(n_markers) / n_markers
    ring = centres[:, :, None] + radius[None, :, None, None] * (
        np.cos(phi)[:, None] * e1[:, :, None] + np.sin(phi)[:, None] * e2[:, :, None])
    if noise_m:
        ring = ring + rng.normal(0.0, noise_m, ring.shape)
    return ring  # (n_t, 10, n_markers, 3)
