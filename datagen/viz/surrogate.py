"""Surrogate views: live loss curves and surrogate predictions against the physics.

Contract:

- ``epoch_logger(stream, name) -> on_epoch``: a callback for the surrogate trainer. Call it
  as ``on_epoch(epoch, train_loss, val_loss=None)`` or ``on_epoch({"epoch": ..,
  "train_loss": .., "val_loss": ..})``; it logs ``surrogate/<name>/loss/train`` and
  ``.../loss/val`` on the ``epoch`` timeline at once, so a connected viewer shows the curves
  while training runs. Extra numeric fields are logged beside them under ``loss/``.
- ``log_surrogate_vs_physics(stream, name, physics, surrogate, target_names)``: (n, k)
  arrays of the physics' and the surrogate's outputs on held-out samples, one ``Points2D``
  scatter per target at ``surrogate/<name>/vs_physics/<target>`` with its identity line,
  and the same as plots with axes in data units (``plot2d``, identity diagonal, three to a
  row) at ``surrogate/<name>/vs_physics_plots/<target>`` for the viewer.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.plot2d import XYSeries, log_xy_plot
from trunklab.datagen.viz.series import entity_name

EPOCH_TIMELINE = "epoch"


def epoch_logger(stream, name: str):
    """The ``on_epoch`` callback for one surrogate (see the module docstring)."""
    root = f"surrogate/{entity_name(name)}/loss"
    stream.log(f"{root}/train", rr.SeriesLines(names="train loss", colors=[[31, 119, 180]]), static=True)
    stream.log(f"{root}/val", rr.SeriesLines(names="validation loss", colors=[[255, 127, 14]]), static=True)

    def on_epoch(epoch, train_loss=None, val_loss=None, **extra) -> None:
        if isinstance(epoch, dict):
            record = dict(epoch)
            epoch = record.pop("epoch")
            train_loss = record.pop("train_loss", train_loss)
            val_loss = record.pop("val_loss", val_loss)
            extra.update(record)
        stream.set_time(EPOCH_TIMELINE, sequence=int(epoch))
        if train_loss is not None:
            stream.log(f"{root}/train", rr.Scalars(float(train_loss)))
        if val_loss is not None:
            stream.log(f"{root}/val", rr.Scalars(float(val_loss)))
        for key, value in extra.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                stream.log(f"{root}/{entity_name(key)}", rr.Scalars(float(value)))
        # The stream's clock is shared: leave no epoch stamp on whatever is logged next.
        stream.disable_timeline(EPOCH_TIMELINE)

    return on_epoch


def log_surrogate_vs_physics(stream, name: str, physics, surrogate, target_names: Sequence[str]) -> None:
    """Surrogate against physics, one scatter per target (see the module docstring)."""
    physics = np.asarray(physics, dtype=float)
    surrogate = np.asarray(surrogate, dtype=float)
    physics = physics[:, None] if physics.ndim == 1 else physics
    surrogate = surrogate[:, None] if surrogate.ndim == 1 else surrogate
    if physics.shape != surrogate.shape:
        raise InputError(f"surrogate: shape {surrogate.shape} differs from physics {physics.shape}")
    if len(target_names) != physics.shape[1]:
        raise InputError(f"target_names: {len(target_names)} names for {physics.shape[1]} targets")
    for k, target in enumerate(target_names):
        root = f"surrogate/{entity_name(name)}/vs_physics/{entity_name(target)}"
        x, y = physics[:, k], surrogate[:, k]
        stream.log(f"{root}/samples", rr.Points2D(np.column_stack([x, y]), radii=-3.0,
                                                  colors=[[31, 119, 180]]), static=True)
        lo, hi = float(min(x.min(), y.min())), float(max(x.max(), y.max()))
        stream.log(f"{root}/identity", rr.LineStrips2D([[[lo, lo], [hi, hi]]], colors=[[120, 120, 120]]),
                   static=True)
        log_xy_plot(stream, f"surrogate/{entity_name(name)}/vs_physics_plots/{entity_name(target)}",
                    [XYSeries(f"{target}: surrogate vs physics", x, y, [31, 119, 180])],
                    f"physics {target}", f"surrogate {target}", identity=True, grid_cell=(k // 3, k % 3))
        ss_res = float(np.sum((y - x) ** 2))
        ss_tot = float(np.sum((x - x.mean()) ** 2))
        stream.log(root, rr.AnyValues(r2=1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan"),
                                      rmse=float(np.sqrt(ss_res / len(x)))), static=True)
