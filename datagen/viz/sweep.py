"""Sweep views: a parameter scatter and per-sample properties keyed by ``sample_id``.

Contract:

- ``log_parameter_scatter(stream, model, sample_id, x, y, x_name, y_name, color_by=None,
  color_name=None)`` logs one ``Points2D`` per sample at ``sweep/<model>/scatter``; each point
  is labelled with its ``sample_id`` and coloured by ``color_by`` (viridis) when given.
  With ``color_by`` it also plots that output against ``x`` and against ``y``.
- ``log_sample_properties(stream, model, sample_id, properties, swept=())`` logs each property
  column (name → (n,) array, units in the name) as a scalar series on the ``sample_id``
  sequence timeline at ``sweep/<model>/properties/<name>``, plus one static ``AnyValues``
  table at ``sweep/<model>/samples`` holding ``sample_id`` and every property, row-aligned.
  The ``sample_id`` is the Parquet column of the same name, so each value is one database
  row. Given the ``swept`` parameter names, every other property (an output) is plotted
  against each swept parameter.

Output-against-parameter plots are scatter plots with axes (``plot2d``), one per pair, at
``sweep/<model>/outputs/<output>/vs_<parameter>``, laid out in one 2D scene: a row per
output, a column per parameter.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.colors import palette_color, scalar_colors
from trunklab.datagen.viz.plot2d import XYSeries, log_xy_plot
from trunklab.datagen.viz.series import entity_name, log_indexed_series

SAMPLE_TIMELINE = "sample_id"


def _sample_ids(sample_id) -> np.ndarray:
    ids = np.asarray(sample_id).reshape(-1)
    if not np.issubdtype(ids.dtype, np.integer):
        raise InputError("sample_id: expected integer ids (the Parquet sample_id column)")
    if len(np.unique(ids)) != len(ids):
        raise InputError("sample_id: ids must be unique, one per sample")
    return ids.astype(np.int64)


def log_parameter_scatter(
    stream, model: str, sample_id, x, y, x_name: str, y_name: str, *, color_by=None, color_name=None
) -> None:
    """Scatter of two sampled parameters (see the module docstring)."""
    ids = _sample_ids(sample_id)
    points = np.column_stack([np.asarray(x, dtype=float), np.asarray(y, dtype=float)])
    if points.shape != (len(ids), 2):
        raise InputError(f"x, y: expected {len(ids)} values each, got {points.shape}")
    colors = None
    if color_by is not None:
        color_by = np.asarray(color_by, dtype=float).reshape(-1)
        if color_by.size != len(ids):
            raise InputError(f"color_by: {color_by.size} values for {len(ids)} samples")
        colors = scalar_colors(color_by)
    # Radii in data units would vanish for parameters of very different scales; negative
    # radii are UI points in Rerun, so the markers stay visible at any zoom.
    root = f"sweep/{entity_name(model)}/scatter"
    stream.log(root, rr.Points2D(points, colors=colors, radii=-4.0,
                                 labels=[f"sample_id={i}" for i in ids], show_labels=False), static=True)
    stream.log(root, rr.AnyValues(x_name=x_name, y_name=y_name, color_name=color_name or "",
                                  sample_id=ids), static=True)
    if color_by is not None:
        name = color_name or "output"
        _log_outputs_against_parameters(stream, model, {x_name: points[:, 0], y_name: points[:, 1]},
                                        {name: color_by})


def _log_outputs_against_parameters(stream, model: str, parameters: Mapping[str, np.ndarray],
                                    outputs: Mapping[str, np.ndarray]) -> None:
    for row, (output, y) in enumerate(outputs.items()):
        for column, (parameter, x) in enumerate(parameters.items()):
            keep = np.isfinite(x) & np.isfinite(y)
            if not keep.any():
                continue
            log_xy_plot(stream, f"sweep/{entity_name(model)}/outputs/{entity_name(output)}/vs_{entity_name(parameter)}",
                        [XYSeries(output, x[keep], y[keep], palette_color(row))], parameter, output,
                        grid_cell=(row, column))


def log_sample_properties(stream, model: str, sample_id, properties: Mapping[str, np.ndarray],
                          swept: Sequence[str] = ()) -> None:
    """Per-sample properties against ``sample_id`` (see the module docstring)."""
    ids = _sample_ids(sample_id)
    columns = {}
    for name, values in properties.items():
        values = np.asarray(values, dtype=float).reshape(-1)
        if values.size != len(ids):
            raise InputError(f"properties[{name!r}]: {values.size} values for {len(ids)} samples")
        columns[name] = values
        log_indexed_series(stream, f"sweep/{entity_name(model)}/properties/{entity_name(name)}",
                           SAMPLE_TIMELINE, ids, values, name=name)
    stream.log(f"sweep/{entity_name(model)}/samples", rr.AnyValues(sample_id=ids, **columns), static=True)
    unknown = [name for name in swept if name not in columns]
    if unknown:
        raise InputError(f"swept: {unknown} are not among the properties")
    if swept:
        _log_outputs_against_parameters(stream, model, {n: columns[n] for n in swept},
                                        {n: v for n, v in columns.items() if n not in swept})
