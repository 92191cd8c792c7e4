"""PNG figures of a diagnosis: measured against model before and after, and residual maps.

``plot_signals`` draws one panel per measurement unit (trial / force level) with the
measured curve, the baseline model and the model with the effect. ``plot_residual_map``
draws the relative RMS of the residual per unit and per time window, before and after, as
an image, so the user sees at a glance which force level and which part of the record the
baseline misses.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_signals(curves: dict, path: Path, title: str) -> Path:
    before = curves["baseline"]
    after = curves.get("with_effect")
    n = len(before)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for i, curve in enumerate(before):
        ax = axes[i // cols][i % cols]
        scale, unit = curve.get("plot_scale", 1.0), curve.get("plot_unit", "")
        ax.plot(curve["t_s"], curve["measured"] * scale, color="0.2", lw=1.0, label="measured")
        ax.plot(curve["t_s"], curve["model"] * scale, color="tab:red", lw=1.0, label="baseline")
        if after is not None:
            ax.plot(after[i]["t_s"], after[i]["model"] * scale, color="tab:green", lw=1.0,
                    ls="--", label="with effect")
        ax.set_title(curve["label"] + (" (held out)" if curve.get("heldout") else ""), fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{curve.get('signal', '')} ({unit})", fontsize=8)
        if i == 0:
            ax.legend(fontsize=7)
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def residual_windows(curves: list[dict], n_windows: int = 8) -> np.ndarray:
    """Relative RMS of the residual per unit (row) and per equal time window (column)."""
    table = np.zeros((len(curves), n_windows))
    for i, curve in enumerate(curves):
        resid = np.asarray(curve["measured"]) - np.asarray(curve["model"])
        scale = np.sqrt(np.mean(np.asarray(curve["measured"]) ** 2)) or 1.0
        chunks = np.array_split(resid.reshape(resid.shape[0], -1), n_windows, axis=0)
        table[i] = [np.sqrt(np.mean(c**2)) / scale for c in chunks]
    return table


def plot_residual_map(curves: dict, path: Path, title: str) -> Path:
    panels = [("baseline", curves["baseline"])]
    if curves.get("with_effect") is not None:
        panels.append(("with effect", curves["with_effect"]))
    maps = [residual_windows(c) for _, c in panels]
    vmax = max(float(m.max()) for m in maps) or 1.0
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 0.5 * len(maps[0]) + 2),
                             squeeze=False)
    for ax, (name, c), m in zip(axes[0], panels, maps):
        image = ax.imshow(m, aspect="auto", cmap="magma", vmin=0, vmax=vmax)
        ax.set_yticks(range(len(c)), [x["label"] for x in c], fontsize=7)
        ax.set_xlabel("time window (equal eighths of the record)")
        ax.set_title(f"relative RMS residual: {name}", fontsize=9)
    fig.colorbar(image, ax=axes[0].tolist(), shrink=0.8)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
