"""A lab's trunk markers into the elephant backbone schema: rings of markers to section centres.

Contract: :func:`elephant_frame(path, lab_map)` returns ``(frame, notes, warnings, fits)``:
``frame`` has the columns of :data:`~trunklab.datagen.measurements.schemas.ELEPHANT_BACKBONE`
at the rod model's control rate (100 Hz), ready for
:func:`~trunklab.datagen.measurements.elephant_backbone.elephant_backbone_from_frame`; ``fits``
holds, per trial, the markers and fitted centres at the file's rate with each ring's residual,
for :mod:`trunklab.datagen.viz.lab_markers`. Per trial: markers are cut to the window, put in
metres and in our axes (``[markers] axes``, ``origin``), their gaps up to ``max_gap_s`` filled
(PCHIP); each section's centre is the ellipse fit of
:func:`trunklab.datagen.elephant.markers.reconstruct_centres` over the ring's markers seen at
that frame (at least 5), or the mapped centre marker; a frame where a ring has fewer than 5
markers after filling is an error naming the section, the time and the markers lost, never
bridged by interpolation. Centres then go to 100 Hz through :func:`~.signals.resample`.

The ring residual (why): the fit returns a centre, not a quality, and a ring that is not one
(a marker swapped between rings, a marker slid on the skin) shows as markers far from any
circle about that centre in the ring's plane; the residual is the RMS over the ring's markers
of their out-of-plane distance and of their radial distance's deviation from the ring's mean
radius. Trunk sections are near circular, so on a clean ring it is the marker noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.readers import trial_recordings, trial_window
from trunklab.datagen.measurements.lab.signals import fill_gaps, resample
from trunklab.datagen.measurements.lab.units import si_factor

MIN_RING_MARKERS = 5
UNCLASSIFIED = "unclassified"


@dataclass(frozen=True, eq=False)
class RingFit:
    """One trial's markers (n_t, n_markers, 3) m, centres (n_t, 10, 3) m and ring residuals
    (n_t, 10) m at the file's rate; ``labels`` name the markers, ``section_of`` their section."""

    trial: str
    t_s: np.ndarray
    labels: tuple[str, ...]
    section_of: tuple[int, ...]
    markers_m: np.ndarray
    centres_m: np.ndarray
    residual_m: np.ndarray


def elephant_frame(path: str | Path, lab_map):
    from trunklab.datagen.elephant.dynamics import CONTROL_HZ

    frames, notes, warnings, fits = [], [], [], []
    for trial, recording in trial_recordings(path, lab_map, warnings):
        if recording.markers is None:
            raise InputError(f"{recording.source}: the file holds no markers")
        fit, trial_warnings, unit = _trial_fit(recording.markers, trial, lab_map.markers, recording.source)
        warnings += [f"trial {trial.name}: {w}" for w in trial_warnings]
        grid = fit.t_s[0] + np.arange(int(np.floor((fit.t_s[-1] - fit.t_s[0]) * CONTROL_HZ + 1e-6)) + 1) / CONTROL_HZ
        rate = recording.markers.rate_hz
        centres = np.stack([np.stack([resample(fit.centres_m[:, s, a], rate, fit.t_s[0], grid)
                                      for a in range(3)], axis=-1) for s in range(10)], axis=1)
        n_t = grid.size
        frames.append(pd.DataFrame({
            "trial": trial.name, "movement_class": trial.movement_class or UNCLASSIFIED,
            "t_s": np.repeat(np.arange(n_t) / CONTROL_HZ, 10),
            "section": np.tile(np.arange(1, 11), n_t),
            "x_m": centres[..., 0].ravel(), "y_m": centres[..., 1].ravel(), "z_m": centres[..., 2].ravel(),
        }))
        residual_mm = fit.residual_m * 1e3
        how = ("ellipse fit of rings" if lab_map.markers.sections else "mapped centre markers")
        notes.append(f"trial {trial.name} ({recording.source}): {len(fit.labels)} markers at {rate:g} Hz "
                     f"in {unit}, {how}; kept {fit.t_s[0]:.3f}-{fit.t_s[-1]:.3f} s, {n_t} samples at "
                     f"{CONTROL_HZ:g} Hz; ring residual median {np.median(residual_mm):.3g} mm, "
                     f"max {np.max(residual_mm):.3g} mm")
        fits.append(fit)
    return pd.concat(frames, ignore_index=True), notes, warnings, fits


def _trial_fit(marker_set, trial, mmap, source):
    unit = mmap.unit or marker_set.unit
    factor = si_factor("length", unit, f"markers of {source}")
    t = marker_set.times_s()
    keep = trial_window(t, trial, "marker frames")
    t = t[keep]
    rings = mmap.sections or {s: (name,) for s, name in mmap.centres.items()}
    labels = tuple(name for s in sorted(rings) for name in rings[s])
    section_of = tuple(s for s in sorted(rings) for _ in rings[s])
    raw = np.stack([marker_set.track(name, source)[keep] for name in labels], axis=1)
    markers = _to_our_axes(raw * factor, mmap.axes)
    warnings = []
    for k, name in enumerate(labels):
        markers[:, k], gaps = fill_gaps(markers[:, k], marker_set.rate_hz, mmap.max_gap_s)
        for gap in gaps:
            state = "filled" if gap.filled else "left open"
            warnings.append(f"marker {name}: {1e3 * gap.duration_s:.0f} ms gap at "
                            f"{t[0] + gap.start_s:.3f} s, {state}")
    seen = np.all(np.isfinite(markers), axis=-1)
    centres = np.empty((t.size, 10, 3))
    residual = np.zeros((t.size, 10))
    for s in range(1, 11):
        cols = [k for k, sec in enumerate(section_of) if sec == s]
        if mmap.centres is not None:
            if not seen[:, cols[0]].all():
                bad = int(np.flatnonzero(~seen[:, cols[0]])[0])
                raise InputError(f"trial {trial.name}: centre marker {labels[cols[0]]} of section {s} is "
                                 f"lost at {t[bad]:.3f} s beyond max_gap_s")
            centres[:, s - 1] = markers[:, cols[0]]
            continue
        centres[:, s - 1], residual[:, s - 1] = _ring_centres(markers[:, cols], seen[:, cols], t,
                                                              [labels[c] for c in cols], s, trial.name)
    if mmap.origin is not None:
        origin = (centres[:, 0].mean(axis=0) if mmap.origin == "base"
                  else _to_our_axes(np.asarray(mmap.origin, float) * factor, mmap.axes))
        centres -= origin
        markers -= origin
    return RingFit(trial.name, t, labels, section_of, markers, centres, residual), warnings, unit


def _ring_centres(ring, seen, t, names, section, trial):
    from trunklab.datagen.elephant.markers import reconstruct_centres

    centres = np.empty((t.size, 3))
    residual = np.empty(t.size)
    counts = seen.sum(axis=1)
    if np.any(counts < MIN_RING_MARKERS):
        bad = int(np.flatnonzero(counts < MIN_RING_MARKERS)[0])
        lost = [n for n, ok in zip(names, seen[bad]) if not ok]
        raise InputError(f"trial {trial}: section {section} keeps {counts[bad]} of {len(names)} markers "
                         f"at {t[bad]:.3f} s (lost: {', '.join(lost)}); the ellipse fit needs "
                         f"{MIN_RING_MARKERS}; raise max_gap_s or cut the window")
    patterns, which = np.unique(seen, axis=0, return_inverse=True)
    for p, pattern in enumerate(patterns):
        frames = np.flatnonzero(which.ravel() == p)
        pts = ring[frames][:, pattern]  # (n_f, M, 3)
        centre = reconstruct_centres(pts[:, None])[:, 0]
        centres[frames] = centre
        residual[frames] = _ring_residual(pts, centre)
    return centres, residual


def _ring_residual(pts: np.ndarray, centre: np.ndarray) -> np.ndarray:
    rel = pts - centre[:, None, :]
    _, _, vt = np.linalg.svd(rel - rel.mean(axis=1, keepdims=True))
    normal = vt[:, 2, :]
    out_of_plane = np.einsum("fmk,fk->fm", rel, normal)
    in_plane = rel - out_of_plane[..., None] * normal[:, None, :]
    radius = np.linalg.norm(in_plane, axis=-1)
    radial = radius - radius.mean(axis=1, keepdims=True)
    return np.sqrt(np.mean(out_of_plane**2 + radial**2, axis=1))


def _to_our_axes(xyz: np.ndarray, axes) -> np.ndarray:
    """Our x, y, z from the lab's: ``axes[i]`` names the lab axis (signed) that is our axis i."""
    out = np.empty_like(xyz)
    for i, name in enumerate(axes):
        sign = -1.0 if name.startswith("-") else 1.0
        out[..., i] = sign * xyz[..., "xyz".index(name.lstrip("-"))]
    return out
