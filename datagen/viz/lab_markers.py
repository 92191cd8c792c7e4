"""A lab's trunk markers beside the section centres fitted to them, with each ring's residual.

Contract: ``log_ring_fits(stream, fits, root="lab")`` logs, per trial of
:class:`~trunklab.datagen.measurements.lab.elephant.RingFit` (m, at the file's rate, time from
the trial's start on timeline ``t``): ``<root>/<trial>/markers`` (points coloured by section),
``<root>/<trial>/centres`` (the fitted centres), ``<root>/<trial>/backbone`` (a strip through
them) and ``<root>/<trial>/ring_residual_mm/section_NN`` (scalars). ``write_ring_fits(fits,
rrd_path)`` writes them to a file and returns its path. A leaf: nothing in the physics imports it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from trunklab.datagen.viz.colors import palette_color
from trunklab.datagen.viz.recording import close_recording, open_recording
from trunklab.datagen.viz.series import TIME_TIMELINE, entity_name, log_scalar_series


def log_ring_fits(stream, fits, root: str = "lab") -> None:
    for fit in fits:
        base = f"{root}/{entity_name(fit.trial)}"
        t = np.asarray(fit.t_s, float) - float(fit.t_s[0])
        n_t, n_markers = fit.markers_m.shape[:2]
        index = [rr.TimeColumn(TIME_TIMELINE, duration=t)]
        colors = np.array([palette_color(s - 1) for s in fit.section_of], dtype=np.uint8)
        stream.log(f"{base}/markers", rr.Points3D.from_fields(radii=[0.004]), static=True)
        # A lost marker stays lost in the picture: NaN points are drawn nowhere.
        stream.send_columns(f"{base}/markers", indexes=index, columns=rr.Points3D.columns(
            positions=fit.markers_m.reshape(-1, 3), colors=np.tile(colors, (n_t, 1)),
        ).partition([n_markers] * n_t))
        stream.log(f"{base}/centres", rr.Points3D.from_fields(radii=[0.008], colors=[[230, 230, 230]]),
                   static=True)
        stream.send_columns(f"{base}/centres", indexes=index, columns=rr.Points3D.columns(
            positions=fit.centres_m.reshape(-1, 3)).partition([fit.centres_m.shape[1]] * n_t))
        stream.log(f"{base}/backbone", rr.LineStrips3D.from_fields(radii=[0.003]), static=True)
        stream.send_columns(f"{base}/backbone", indexes=index, columns=rr.LineStrips3D.columns(
            strips=list(fit.centres_m)))
        for s in range(fit.residual_m.shape[1]):
            log_scalar_series(stream, f"{base}/ring_residual_mm/section_{s + 1:02d}", t,
                              fit.residual_m[:, s] * 1e3, name=f"section {s + 1} ring residual (mm)",
                              color=palette_color(s))


def write_ring_fits(fits, rrd_path: str | Path) -> Path:
    stream, _ = open_recording("trunklab_lab_markers", Path(rrd_path))
    log_ring_fits(stream, fits)
    close_recording(stream)
    return Path(rrd_path)
