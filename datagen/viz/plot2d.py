"""x-y plots with axes, ticks and a legend, drawn as 2D primitives for a ``Spatial2DView``.

Rerun's time-series view plots against a timeline only, and a 2D view has no axes; an
output against a swept parameter, or an error against the step of a diagnosis, needs both
axes in data units. Contract: ``log_xy_plot(stream, root, series, x_name, y_name,
x_tick_labels=None)`` logs every ``XYSeries`` (points, a line, or both) in a fixed plot box
of ``PLOT_WIDTH`` x ``PLOT_HEIGHT`` scene units (y up, drawn negated for the y-down 2D view), with the frame, five ticks per axis
labelled in data units, the x name below, the y name as the title above, and a legend
when there are several series, under ``root`` (``root/frame``,
``root/ticks``, ``root/series/<name>``, ``root/legend``). The data themselves stay in an
``AnyValues`` beside each series (``x``, ``y``), so a reader gets numbers, not pixels.
``PLOT_BOUNDS`` are the scene bounds a view needs to show one plot; ``grid_cell`` places
plots side by side in one view.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.series import entity_name

PLOT_WIDTH, PLOT_HEIGHT = 1.6, 1.0
# Room left of and below the box for tick labels, above it for the legend.
# A 2D view's y axis points down (image convention): every y is drawn negated.
PLOT_BOUNDS = {"x_range": (-0.42, PLOT_WIDTH + 0.08), "y_range": (-(PLOT_HEIGHT + 0.28), 0.26)}
_AXIS_COLOR = [110, 110, 110]


@dataclass(frozen=True)
class XYSeries:
    name: str
    x: np.ndarray
    y: np.ndarray
    color: Sequence[int]
    style: str = "points"  # "points", "line" or "both"


def nice_ticks(lo: float, hi: float, n: int = 5) -> np.ndarray:
    """Round tick values covering [lo, hi] (steps of 1, 2 or 5 times a power of ten)."""
    if not np.isfinite(lo) or not np.isfinite(hi):
        raise InputError("plot: the data hold no finite value")
    if hi <= lo:
        pad = abs(lo) * 0.05 or 1.0
        lo, hi = lo - pad, hi + pad
    raw = (hi - lo) / max(n - 1, 1)
    power = 10.0 ** np.floor(np.log10(raw))
    step = next(m * power for m in (1, 2, 2.5, 5, 10) if m * power >= raw)
    return np.arange(np.floor(lo / step) * step, hi + step * 0.999, step)


def _screen(values: np.ndarray, ticks: np.ndarray, size: float) -> np.ndarray:
    return (values - ticks[0]) / (ticks[-1] - ticks[0]) * size


def _up(points) -> np.ndarray:
    """Scene coordinates of plot points (x right, y up) in a y-down 2D view."""
    points = np.array(points, dtype=float)
    points[..., 1] *= -1.0
    return points


def _label(value: float) -> str:
    return f"{value:.4g}"


def grid_offset(row: int, column: int) -> list[float]:
    """Where plot (row, column) of a grid of plots sits in one 2D scene."""
    return [column * (PLOT_WIDTH + 0.9), row * (PLOT_HEIGHT + 0.7), 0.0]


def log_xy_plot(stream, root: str, series: Sequence[XYSeries], x_name: str, y_name: str,
                *, x_tick_labels: Sequence[str] | None = None, identity: bool = False,
                grid_cell: tuple[int, int] | None = None, legend: bool = True) -> None:
    """One x-y plot under ``root`` (see the module docstring); everything is static.

    ``grid_cell=(row, column)`` moves the plot to that cell, so several plots under one
    parent share a 2D view side by side; ``identity`` gives both axes one range and draws
    the diagonal; ``legend=False`` leaves the legend out where the title says it all.
    """
    if grid_cell is not None:
        stream.log(root, rr.Transform3D(translation=grid_offset(*grid_cell)), static=True)
    if not series:
        raise InputError(f"{root}: a plot needs at least one series")
    xs = [np.asarray(s.x, dtype=float).reshape(-1) for s in series]
    ys = [np.asarray(s.y, dtype=float).reshape(-1) for s in series]
    for s, x, y in zip(series, xs, ys):
        if x.shape != y.shape:
            raise InputError(f"{root}: series {s.name!r} has {x.size} x values and {y.size} y values")
    all_x, all_y = np.concatenate(xs), np.concatenate(ys)
    finite_x, finite_y = all_x[np.isfinite(all_x)], all_y[np.isfinite(all_y)]
    if finite_x.size == 0 or finite_y.size == 0:
        raise InputError(f"{root}: the data hold no finite value")
    if identity:  # the same range on both axes, so the diagonal is the identity
        lo, hi = min(finite_x.min(), finite_y.min()), max(finite_x.max(), finite_y.max())
        x_ticks = y_ticks = nice_ticks(lo, hi, 4)
    else:
        x_ticks = nice_ticks(finite_x.min(), finite_x.max(), 4)
        y_ticks = nice_ticks(finite_y.min(), finite_y.max(), 4)
        if y_ticks[-1] - finite_y.max() < 0.1 * (y_ticks[-1] - y_ticks[0]):
            # Headroom: a point on the top edge would sit under the title.
            y_ticks = np.append(y_ticks, 2 * y_ticks[-1] - y_ticks[-2])
    if x_tick_labels is not None:
        x_ticks = np.arange(len(x_tick_labels), dtype=float)
        x_ticks = np.array([-0.5, *x_ticks, len(x_tick_labels) - 0.5]) if len(x_ticks) else x_ticks

    box = [[0, 0], [PLOT_WIDTH, 0], [PLOT_WIDTH, PLOT_HEIGHT], [0, PLOT_HEIGHT], [0, 0]]
    stream.log(f"{root}/frame", rr.LineStrips2D([_up(box)], colors=[_AXIS_COLOR], radii=-0.75), static=True)
    if identity:
        stream.log(f"{root}/identity", rr.LineStrips2D([_up([[0, 0], [PLOT_WIDTH, PLOT_HEIGHT]])],
                                                       colors=[[160, 160, 160]], radii=-0.75), static=True)
    # Tick marks as short strips; labels as invisible points carrying text.
    if x_tick_labels is not None:
        at, text = np.arange(len(x_tick_labels), dtype=float), [str(t) for t in x_tick_labels]
    else:
        at, text = x_ticks, [_label(v) for v in x_ticks]
    x_pos = _screen(at, x_ticks, PLOT_WIDTH)
    y_pos = _screen(y_ticks, y_ticks, PLOT_HEIGHT)
    marks = [[[x, 0.0], [x, -0.02]] for x in x_pos] + [[[0.0, y], [-0.02, y]] for y in y_pos]
    stream.log(f"{root}/ticks", rr.LineStrips2D(_up(marks), colors=[_AXIS_COLOR], radii=-0.75), static=True)
    stream.log(f"{root}/ticks/x", rr.Points2D(_up(np.column_stack([x_pos, np.full_like(x_pos, -0.06)])),
                                              labels=text, radii=0.0, colors=[_AXIS_COLOR],
                                              show_labels=True), static=True)
    stream.log(f"{root}/ticks/y", rr.Points2D(_up(np.column_stack([np.full_like(y_pos, -0.09), y_pos])),
                                              labels=[_label(v) for v in y_ticks], radii=0.0,
                                              colors=[_AXIS_COLOR], show_labels=True), static=True)
    # The y name is the plot's title, above the box: a label beside the y ticks would cover them.
    stream.log(f"{root}/ticks/names", rr.Points2D(_up([[PLOT_WIDTH / 2, -0.19], [0.25, PLOT_HEIGHT + 0.18]]),
                                                  labels=[x_name, y_name], radii=0.0, colors=[[40, 40, 40]],
                                                  show_labels=True), static=True)

    for k, (s, x, y) in enumerate(zip(series, xs, ys)):
        entity = f"{root}/series/{entity_name(s.name)}"
        points = _up(np.column_stack([_screen(x, x_ticks, PLOT_WIDTH), _screen(y, y_ticks, PLOT_HEIGHT)]))
        if s.style in ("line", "both"):
            stream.log(f"{entity}/line", rr.LineStrips2D([points], colors=[s.color], radii=-1.5), static=True)
        if s.style in ("points", "both"):
            stream.log(f"{entity}/points", rr.Points2D(points, colors=[s.color], radii=-3.0), static=True)
        stream.log(entity, rr.AnyValues(name=s.name, x=x, y=y), static=True)
        if legend and len(series) > 1:  # legend: a coloured marker and a name per series, inside the box's top
            stream.log(f"{root}/legend/{k}", rr.Points2D(_up([[PLOT_WIDTH - 0.45, PLOT_HEIGHT - 0.08 - 0.12 * k]]),
                                                         labels=[s.name], colors=[s.color], radii=-4.0,
                                                         show_labels=True), static=True)
