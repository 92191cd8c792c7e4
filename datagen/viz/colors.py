"""Colours for recordings: a perceptual scalar colour map and a categorical palette.

Contract: ``scalar_colors(values, lo, hi) -> (n, 3) uint8`` maps scalars linearly onto the
viridis ramp (clipped to [lo, hi]); ``group_colors(labels) -> (n, 3) uint8`` gives each
distinct label a fixed colour, in order of first appearance, so the same groups always get
the same colours. Pure numpy: no plotting library is loaded for a recording.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# Seventeen evenly spaced samples of matplotlib's viridis (perceptually uniform, colour-blind
# safe); linear interpolation between them stays within 5 RGB levels of the full table.
_VIRIDIS_STOPS = np.array(
    [
        [68, 1, 84], [72, 24, 106], [71, 45, 123], [66, 64, 134], [59, 82, 139], [51, 99, 141],
        [44, 114, 142], [38, 130, 142], [33, 145, 140], [31, 160, 136], [40, 174, 128],
        [63, 188, 115], [94, 201, 98], [132, 212, 75], [173, 220, 48], [216, 226, 25],
        [253, 231, 37],
    ],
    dtype=float,
)

# Tableau-10: distinct hues for categorical groups (muscle groups, rod families).
_PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.uint8,
)


def scalar_colors(values: np.ndarray, lo: float | None = None, hi: float | None = None) -> np.ndarray:
    """RGB colours (uint8, shape ``values.shape + (3,)``) for scalars on [lo, hi].

    ``lo``/``hi`` default to the data range; a flat range maps everything to the ramp's
    start, which keeps a zero-force frame dark rather than dividing by zero.
    """
    x = np.asarray(values, dtype=float)
    lo = float(np.nanmin(x)) if lo is None else float(lo)
    hi = float(np.nanmax(x)) if hi is None else float(hi)
    span = hi - lo
    u = np.zeros_like(x) if span <= 0 else np.clip((x - lo) / span, 0.0, 1.0)
    u = np.nan_to_num(u, nan=0.0)
    position = u * (len(_VIRIDIS_STOPS) - 1)
    left = np.minimum(position.astype(int), len(_VIRIDIS_STOPS) - 2)
    frac = (position - left)[..., None]
    rgb = _VIRIDIS_STOPS[left] * (1.0 - frac) + _VIRIDIS_STOPS[left + 1] * frac
    return np.rint(rgb).astype(np.uint8)


def palette_color(index: int) -> np.ndarray:
    """The categorical colour number ``index`` (cycles after ten)."""
    return _PALETTE[index % len(_PALETTE)]


def group_colors(labels: Sequence[str]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Per-item colours for categorical ``labels`` and the label → colour legend."""
    legend: dict[str, np.ndarray] = {}
    for label in labels:
        if label not in legend:
            legend[label] = palette_color(len(legend))
    colors = np.array([legend[label] for label in labels], dtype=np.uint8).reshape(-1, 3)
    return colors, legend
