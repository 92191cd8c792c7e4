"""What a lab file holds once read: analog channels and marker trajectories, in file units.

Contract: every reader (:mod:`.c3d`, :mod:`.trc`, :mod:`.matlab`, :mod:`.table`) returns a
:class:`LabRecording`. Channels keep the file's own labels, units and rates; nothing is
converted or resampled here (that is :mod:`.human` and :mod:`.elephant`'s job, driven by the
map). Missing marker samples are NaN. ``dropped_frames`` counts frames the file's own frame
numbers or time stamps skip, which readers report rather than hide.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trunklab.datagen.errors import InputError


@dataclass(frozen=True, eq=False)
class AnalogChannel:
    """One analog channel: ``values`` (n,) sampled at ``rate_hz`` from ``start_s``."""

    label: str
    values: np.ndarray
    rate_hz: float
    unit: str | None
    start_s: float = 0.0

    def times_s(self) -> np.ndarray:
        return self.start_s + np.arange(self.values.size) / self.rate_hz


@dataclass(frozen=True, eq=False)
class MarkerSet:
    """Marker trajectories ``positions`` (n_t, n_markers, 3), NaN where a marker is lost."""

    labels: tuple[str, ...]
    positions: np.ndarray
    rate_hz: float
    unit: str | None
    start_s: float = 0.0

    def times_s(self) -> np.ndarray:
        return self.start_s + np.arange(self.positions.shape[0]) / self.rate_hz

    def track(self, label: str, source: str) -> np.ndarray:
        if label not in self.labels:
            raise InputError(f"{source}: no marker {label!r} (the file has "
                             f"{_listing(self.labels)})")
        return self.positions[:, self.labels.index(label), :]


@dataclass(frozen=True, eq=False)
class LabRecording:
    """One file as read: its analog channels by label and its markers (or ``None``)."""

    source: str
    format: str
    analogs: dict[str, AnalogChannel]
    markers: MarkerSet | None = None
    dropped_frames: int = 0
    notes: tuple[str, ...] = field(default=())

    def channel(self, label: str) -> AnalogChannel:
        if label not in self.analogs:
            raise InputError(f"{self.source}: no channel {label!r} (the file has "
                             f"{_listing(self.analogs)})")
        return self.analogs[label]


def _listing(names) -> str:
    names = list(names)
    if not names:
        return "none"
    shown = ", ".join(repr(n) for n in names[:12])
    return shown + (f" and {len(names) - 12} more" if len(names) > 12 else "")


def check_rate(rate_hz, source: str, what: str) -> float:
    rate = float(np.asarray(rate_hz, dtype=float).ravel()[0]) if np.size(rate_hz) else 0.0
    if not np.isfinite(rate) or rate <= 0:
        raise InputError(f"{source}: {what} rate {rate!r} Hz is not a sampling rate")
    return rate
