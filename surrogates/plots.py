"""PNG of a surrogate against the physics on held-out samples (matplotlib, no display).

Panels: for a time-series output, the physics and the surrogate on the held-out samples with
the median, worst and best error; for every other output, surrogate against physics with the
identity line; for elephant-inverse, the per-segment curvature MAE reached by the surrogate's
forces, by the linear laws' and by the quadratic laws' (log scale).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.surrogates.features import Columns
from trunklab.surrogates.metrics import per_sample_error
from trunklab.surrogates.models.base import SurrogateSpec


def plot_against_physics(
    spec: SurrogateSpec, truth: Columns, prediction: Columns, result: dict, path: Path
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("series" if b.shared_scale else "scatter", b) for b in spec.outputs]
    if "curvature_mae_surrogate" in result:
        panels.append(("segments", None))
    n_cols = min(3, len(panels))
    n_rows = int(np.ceil(len(panels) / n_cols))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(4.2 * n_cols, 3.4 * n_rows), squeeze=False)
    for ax, (kind, block) in zip(axes.ravel(), panels):
        if kind == "series":
            _series_panel(ax, block, truth, prediction)
        elif kind == "scatter":
            _scatter_panel(ax, block, truth, prediction)
        else:
            _segments_panel(ax, result)
    for ax in axes.ravel()[len(panels):]:
        ax.axis("off")
    fig.suptitle(f"{spec.name}: surrogate against physics, {len(next(iter(truth.values())))} held-out rows")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _series_panel(ax, block, truth, prediction):
    true, pred = truth[block.column], prediction[block.column]
    err = per_sample_error(block, pred, true)
    order = np.argsort(err)
    picks = {"best": order[0], "median": order[len(order) // 2], "worst": order[-1]}
    for (label, i), colour in zip(picks.items(), ("tab:green", "tab:blue", "tab:red")):
        ax.plot(true[i], color=colour, lw=1.5, label=f"physics ({label}, {100 * err[i]:.1f}%)")
        ax.plot(pred[i], color=colour, lw=1.0, ls="--")
    ax.set_xlabel("sample index")
    ax.set_ylabel(block.column)
    ax.set_title(f"{block.column} (dashed: surrogate)", fontsize=9)
    ax.legend(fontsize=7)


def _scatter_panel(ax, block, truth, prediction):
    true = np.ravel(truth[block.column])
    pred = np.ravel(prediction[block.column])
    ax.scatter(true, pred, s=6, alpha=0.6)
    lo, hi = float(np.nanmin(true)), float(np.nanmax(true))
    ax.plot([lo, hi], [lo, hi], color="k", lw=0.8)
    ax.set_xlabel(f"physics {block.column}")
    ax.set_ylabel("surrogate")
    ax.set_title(block.column, fontsize=9)


def _segments_panel(ax, result):
    sets = [(label, np.asarray(result[f"curvature_mae_{key}"]))
            for label, key in (("linear laws", "linear_laws"), ("quadratic laws", "quadratic_laws"),
                               ("surrogate", "surrogate")) if f"curvature_mae_{key}" in result]
    seg = np.arange(1, len(sets[0][1]) + 1)
    width = 0.8 / len(sets)
    for k, (label, mae) in enumerate(sets):
        ax.bar(seg + (k - (len(sets) - 1) / 2) * width, mae, width=width, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("segment (base → tip)")
    ax.set_ylabel("curvature MAE (deg/m)")
    ax.set_title("forces driving the physics", fontsize=9)
    ax.legend(fontsize=7)
