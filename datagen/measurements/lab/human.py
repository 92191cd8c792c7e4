"""A lab's force cell and T8 laser into the human time-series schema.

Contract: :func:`human_frame(path, lab_map)` returns ``(frame, notes, warnings)``: ``frame``
has the columns of :data:`~trunklab.datagen.measurements.schemas.HUMAN_SERIES` (one row per
sample, every trial of the map), ready for
:func:`~trunklab.datagen.measurements.human_series.human_series_from_frame`, which checks it as
it checks our own files. Per trial: the mapped channels are cut to the trial's window, given
their units (``SI = factor(unit) * (scale * raw + offset)``), their short gaps filled (longer
ones are an error), put on the model's time base (:func:`~.signals.resample`), and the record
is started ``pre_onset_s`` before the step onset found in the force channel. ``notes`` say what
was understood, ``warnings`` what looks wrong (clipping, dropped frames, filled gaps, a
displacement moving against the push, a unit the map overrides).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.readers import trial_recordings, trial_window
from trunklab.datagen.measurements.lab.signals import (
    anti_alias,
    clipped_fraction,
    fill_gaps,
    resample,
    step_onset,
)
from trunklab.datagen.measurements.lab.units import si_factor

CLIPPED_WARN_FRACTION = 0.005


def human_frame(path: str | Path, lab_map) -> tuple[pd.DataFrame, list[str], list[str]]:
    frames, notes, warnings = [], [], []
    for trial, recording in trial_recordings(path, lab_map, warnings):
        frame, trial_notes, trial_warnings = _trial_frame(recording, trial, lab_map)
        frames.append(frame)
        notes += trial_notes
        warnings += [f"trial {trial.name}: {w}" for w in trial_warnings]
    return pd.concat(frames, ignore_index=True), notes, warnings


def _channel_si(recording, channel_map, quantity, trial, max_gap_s, warnings):
    channel = recording.channel(channel_map.channel)
    unit = channel_map.unit or channel.unit
    what = f"{channel_map.role} channel {channel.label!r}"
    factor = si_factor(quantity, unit, what)
    if (channel_map.unit and channel.unit and _is_unit_of(quantity, channel.unit)
            and si_factor(quantity, channel.unit, what) != factor * channel_map.scale):
        # A calibrated volt channel is normal; a length overridden by another length is not.
        warnings.append(f"{what}: the file says {channel.unit}, the map says {channel_map.unit} "
                        f"(scale {channel_map.scale:g}); the map is used")
    t = channel.times_s()
    keep = trial_window(t, trial, f"samples of {what}")
    raw = channel.values[keep]
    clipped = clipped_fraction(raw)
    if clipped > CLIPPED_WARN_FRACTION:
        warnings.append(f"{what} sits at its extreme in {100 * clipped:.1f}% of samples: clipped?")
    offset = channel_map.offset if isinstance(channel_map.offset, float) else 0.0
    values, gaps = fill_gaps(channel_map.scale * raw + offset, channel.rate_hz, max_gap_s)
    for gap in gaps:
        where = f"{what} has a {1e3 * gap.duration_s:.0f} ms gap at {t[keep][0] + gap.start_s:.3f} s"
        if not gap.filled:
            raise InputError(f"trial {trial.name}: {where}, longer than [time_base] max_gap_s or at "
                             "the record's edge; cut the window around it")
        warnings.append(f"{where}, filled")
    return values * factor, channel.rate_hz, float(t[keep][0]), unit, factor


def _is_unit_of(quantity: str, unit: str) -> bool:
    try:
        si_factor(quantity, unit, "")
    except InputError:
        return False
    return True


def _trial_frame(recording, trial, lab_map):
    warnings: list[str] = []
    tb = lab_map.time_base
    force, f_rate, f_start, f_unit, f_factor = _channel_si(
        recording, lab_map.force, "force", trial, tb.max_gap_s, warnings)
    disp, d_rate, d_start, d_unit, d_factor = _channel_si(
        recording, lab_map.displacement, "length", trial, tb.max_gap_s, warnings)
    rate = tb.sample_rate_hz or f_rate
    f_times = f_start + np.arange(force.size) / f_rate
    onset, baseline, step = step_onset(f_times, anti_alias(force, f_rate, rate))
    if not np.isfinite(onset):
        raise InputError(f"trial {trial.name}: the force channel is constant; no push to find")
    start = f_start if tb.pre_onset_s is None else onset - tb.pre_onset_s
    end = min(f_times[-1], d_start + (disp.size - 1) / d_rate)
    if start < max(f_start, d_start) - 0.5 / rate:
        raise InputError(f"trial {trial.name}: pre_onset_s {tb.pre_onset_s:g} s reaches before the "
                         f"record (onset at {onset:.3f} s, data from {max(f_start, d_start):.3f} s)")
    start = max(start, f_start, d_start)
    # Snap to the force channel's own samples where the rates agree: nothing is interpolated.
    if abs(rate - f_rate) < 1e-9 * rate:
        start = f_start + np.ceil((start - f_start) * f_rate - 1e-6) / f_rate
    duration = end - start if tb.duration_s is None else tb.duration_s
    n = int(np.floor(duration * rate + 1e-6)) + (1 if tb.duration_s is None else 0)
    grid = start + np.arange(n) / rate
    if n < 3 or grid[-1] > end + 1e-9:
        raise InputError(f"trial {trial.name}: duration_s {duration:g} s from {start:.3f} s runs past "
                         f"the record's end at {end:.3f} s")
    force_grid = resample(force, f_rate, f_start, grid)
    disp_grid = resample(disp, d_rate, d_start, grid)
    before = grid < onset
    for role, values, cmap in (("force", force_grid, lab_map.force), ("displacement", disp_grid, lab_map.displacement)):
        if cmap.offset == "baseline":
            if not before.any():
                raise InputError(f"trial {trial.name}: {role} offset \"baseline\" needs samples before "
                                 "the onset; set [time_base] pre_onset_s")
            values -= np.median(values[before])
    fmax = trial.force_max_N
    if fmax is None:
        fmax = float(np.round(abs(step), 1))
        warnings.append(f"force_max_N not in the map; the force's step, {fmax:g} N, is used")
    after = grid >= onset
    moving = after.sum() > 3 and np.std(force_grid[after]) > 0 and np.std(disp_grid[after]) > 0
    if moving and np.corrcoef(force_grid[after], disp_grid[after])[0, 1] < -0.5:
        warnings.append("the displacement moves against the push; scale = -1 in [displacement]?")
    for label, channel_rate in (("force", f_rate), ("displacement", d_rate)):
        if channel_rate < rate * (1 - 1e-9):
            warnings.append(f"{label} upsampled from {channel_rate:g} Hz to {rate:g} Hz")
    peak_mm = float(np.max(np.abs(disp_grid))) * 1e3
    notes = [f"trial {trial.name} ({recording.source}): force {lab_map.force.channel!r} {f_rate:g} Hz "
             f"in {f_unit} (x{f_factor:g} to N), displacement {lab_map.displacement.channel!r} "
             f"{d_rate:g} Hz in {d_unit} (x{d_factor:g} to m); onset {onset:.4f} s, step "
             f"{step:.4g} N; kept {start:.4f}-{grid[-1]:.4f} s at {rate:g} Hz ({n} samples); "
             f"force_max_N {fmax:g}, peak displacement {peak_mm:.3g} mm "
             f"({peak_mm / max(abs(fmax), 1e-12):.3g} mm/N)"]
    subject = lab_map.subject
    frame = pd.DataFrame({
        "subject": subject.name, "trial": trial.name, "age_y": subject.age_y,
        "mass_kg": subject.mass_kg, "height_cm": subject.height_cm, "force_max_N": fmax,
        "t_s": np.arange(n) / rate, "force_N": force_grid, "displacement_mm": disp_grid * 1e3,
    })
    return frame, notes, warnings
