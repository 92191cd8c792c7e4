"""Diagnosis views: measured against model before and after, and residuals by segment.

Contract::

    log_diagnosis(target, *, model, t_s, measured, before, after=None,
                  segment_labels, residual_before, residual_after=None,
                  error_before, error_after=None, effect=None, ranking=(),
                  channel_names=None, units="") -> Path | None

- ``target``: an open ``rr.RecordingStream``, or a path: then a recording is opened there
  with the diagnosis blueprint, written and closed, and the path is returned.
- ``t_s``: (T,) times shared by every channel, or an array shaped like ``measured``.
- ``measured``, ``before`` (baseline model), ``after`` (model with ``effect`` at its fitted
  strength; ``None`` when no effect was accepted): (T,) or (T, C) in the signal's units.
- ``segment_labels`` (S,), ``residual_before``/``residual_after`` (S,): a residual summary
  per segment (relative RMS per trunk section, force level or trial).
- ``error_before``/``error_after``: the headline relative RMS errors; ``ranking``: pairs
  ``(effect_name, score)``, best first.
- ``error_steps``: pairs ``(label, held-out error)`` of a stepwise diagnosis (the baseline,
  then after each accepted effect), or empty.

Entities: ``diagnosis/<model>/signals/<channel>/{measured,before,after}`` (scalars on ``t``),
``diagnosis/<model>/residual_by_segment/{before,after}`` (bar charts, labels in a static
``AnyValues``; drawn for the viewer as the plot ``diagnosis/<model>/residual_plot``), ``diagnosis/<model>/summary`` (a markdown text document) and
``diagnosis/<model>/errors`` (``AnyValues``) and, for a stepwise diagnosis,
``diagnosis/<model>/heldout_error_by_step`` (scalars on the ``step`` sequence, labels in a
static ``AnyValues``). ``diagnosis/<model>/error_plot`` draws the falling error as a plot
with axes (``plot2d``): the held-out error after each accepted step, or, for a single effect,
the error before and after it, in the baseline and with-effect colours.

Measured, baseline and with-effect series are styled by ``series.ROLE_STYLES`` in every
view (measured as grey points, the models as orange and blue lines, bars likewise).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.plot2d import XYSeries, log_xy_plot
from trunklab.datagen.viz.series import ROLE_STYLES, entity_name, log_indexed_series, log_scalar_series

_ROLE = {"measured": "measured", "before": "baseline", "after": "with_effect"}
_SERIES_COLORS = {kind: ROLE_STYLES[role]["color"] for kind, role in _ROLE.items()}


def _as_columns(name: str, values, n_time: int | None = None) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or (n_time is not None and array.shape[0] != n_time):
        raise InputError(f"{name}: expected shape (T,) or (T, C), got {np.shape(values)}")
    return array


def _summary_markdown(model, effect, error_before, error_after, ranking) -> str:
    lines = [f"# Diagnosis: {model}", "", f"- baseline error (relative RMS): {error_before:.4g}"]
    if error_after is not None:
        lines.append(f"- with `{effect}`: {error_after:.4g}")
    lines.append(f"- missing effect: {'`' + effect + '`' if effect else 'none found'}")
    if ranking:
        lines += ["", "| rank | effect | score |", "|---|---|---|"]
        lines += [f"| {i} | {name} | {score:.4g} |" for i, (name, score) in enumerate(ranking, 1)]
    return "\n".join(lines)


def _log_error_plot(stream, root, error_steps, error_before, error_after, effect) -> None:
    if error_steps:
        labels = [label for label, _ in error_steps]
        errors = np.array([e for _, e in error_steps], dtype=float)
        y_name = "held-out error (relative RMS)"
    else:
        labels, errors = ["baseline"], [float(error_before)]
        if error_after is not None:
            labels.append(f"+ {effect}")
            errors.append(float(error_after))
        errors = np.asarray(errors)
        y_name = "error (relative RMS)"
    steps = np.arange(len(errors), dtype=float)
    effect_color = ROLE_STYLES["with_effect"]["color"]
    series = [XYSeries("baseline", steps[:1], errors[:1], ROLE_STYLES["baseline"]["color"])]
    if len(errors) > 1:
        # The path starts at the baseline; its markers only after it, so the orange one stays visible.
        series += [XYSeries("path", steps, errors, effect_color, style="line"),
                   XYSeries("after each accepted effect", steps[1:], errors[1:], effect_color)]
    # Orange for the baseline point, blue for the path after it: the colours of the signals.
    log_xy_plot(stream, f"{root}/error_plot", series, "step", y_name, x_tick_labels=labels, legend=False)


def log_diagnosis(
    target,
    *,
    model: str,
    t_s,
    measured,
    before,
    segment_labels: Sequence[str],
    residual_before,
    error_before: float,
    after=None,
    residual_after=None,
    error_after: float | None = None,
    effect: str | None = None,
    ranking: Sequence[tuple[str, float]] = (),
    channel_names: Sequence[str] | None = None,
    units: str = "",
    error_steps: Sequence[tuple[str, float]] = (),
) -> Path | None:
    """Log one diagnosis (see the module docstring)."""
    if not isinstance(target, rr.RecordingStream):
        from trunklab.datagen.viz.blueprint import diagnosis_blueprint
        from trunklab.datagen.viz.recording import close_recording, open_recording

        path = Path(target)
        stream, _ = open_recording("trunklab_diagnosis", path, blueprint=diagnosis_blueprint(model))
        log_diagnosis(
            stream, model=model, t_s=t_s, measured=measured, before=before, after=after,
            segment_labels=segment_labels, residual_before=residual_before,
            residual_after=residual_after, error_before=error_before, error_after=error_after,
            effect=effect, ranking=ranking, channel_names=channel_names, units=units,
            error_steps=error_steps,
        )
        close_recording(stream)
        return path

    stream = target
    root = f"diagnosis/{entity_name(model)}"
    signals = {"measured": _as_columns("measured", measured)}
    n_time, n_channels = signals["measured"].shape
    signals["before"] = _as_columns("before", before, n_time)
    if after is not None:
        signals["after"] = _as_columns("after", after, n_time)
    for name, array in signals.items():
        if array.shape[1] != n_channels:
            raise InputError(f"{name}: {array.shape[1]} channels, measured has {n_channels}")
    times = np.asarray(t_s, dtype=float)
    times = np.broadcast_to(times[:, None] if times.ndim == 1 else times, (n_time, n_channels))
    names = list(channel_names) if channel_names is not None else [f"channel_{i}" for i in range(n_channels)]
    if len(names) != n_channels:
        raise InputError(f"channel_names: {len(names)} names for {n_channels} channels")
    suffix = f" ({units})" if units else ""
    for c, channel in enumerate(names):
        for kind, array in signals.items():
            log_scalar_series(stream, f"{root}/signals/{entity_name(channel)}/{kind}", times[:, c],
                              array[:, c], name=f"{channel} {kind}{suffix}")

    labels = [str(label) for label in segment_labels]
    for kind, residual in (("before", residual_before), ("after", residual_after)):
        if residual is None:
            continue
        residual = np.asarray(residual, dtype=float).reshape(-1)
        if residual.size != len(labels):
            raise InputError(f"residual_{kind}: {residual.size} values for {len(labels)} segments")
        stream.log(f"{root}/residual_by_segment/{kind}",
                   rr.BarChart(residual, color=_SERIES_COLORS[kind]), static=True)
        stream.log(f"{root}/residual_by_segment/{kind}", rr.AnyValues(segment_labels=labels), static=True)
    # Overlaid bars hide the smaller after-bars; a plot shows both at every segment.
    residual_series = [XYSeries(_ROLE[kind].replace("_", " "), np.arange(len(labels), dtype=float),
                                np.asarray(values, dtype=float).reshape(-1), _SERIES_COLORS[kind], style="both")
                       for kind, values in (("before", residual_before), ("after", residual_after))
                       if values is not None]
    log_xy_plot(stream, f"{root}/residual_plot", residual_series, "segment", "relative RMS residual",
                x_tick_labels=labels)

    if error_steps:
        # The held-out error after each accepted effect, on a "step" sequence (0: the baseline).
        log_indexed_series(stream, f"{root}/heldout_error_by_step", "step", np.arange(len(error_steps)),
                           np.array([e for _, e in error_steps], dtype=float), name="held-out error")
        stream.log(f"{root}/heldout_error_by_step", rr.AnyValues(
            step_labels=[label for label, _ in error_steps]), static=True)
    _log_error_plot(stream, root, error_steps, error_before, error_after, effect)
    stream.log(f"{root}/errors", rr.AnyValues(
        error_before=float(error_before),
        error_after=float("nan") if error_after is None else float(error_after),
        missing_effect=effect or "",
    ), static=True)
    stream.log(f"{root}/summary", rr.TextDocument(
        _summary_markdown(model, effect, error_before, error_after, list(ranking)),
        media_type=rr.MediaType.MARKDOWN), static=True)
    return None
