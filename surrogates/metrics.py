"""Held-out error measures, per output and per region of the input space.

- A time series (``shared_scale`` block): the relative L2 error ‖ŷ − y‖₂ / ‖y‖₂ per sample,
  averaged over samples (the human-forward target is on this).
- A scalar: the relative error |ŷ − y| / |y| per sample, averaged.
- A per-segment vector (curvature, length, forces): values can cross zero, so the relative
  error is the MAE divided by the mean |y| over the split, and the MAE per segment is kept.

Regions: every scalar input is cut into terciles over the held-out samples, and the headline
error (the first output's per-sample error) is averaged in each; the worst region says where
the surrogate is weakest.
"""

from __future__ import annotations

import numpy as np

from trunklab.surrogates.features import Block, Columns

#: Short names of the contract's keys (``trunklab surrogate eval`` → ``heldout``).
ALIASES = {
    "t8_displacement_mm": "t8_series",
    "d0_mm": "d0",
    "wn_Hz": "wn",
    "wd_Hz": "wd",
    "K_N_per_m": "K",
    "M_kg": "M",
    "damping_ratio_identified": "damping_ratio_identified",
}


def metric_key(block: Block) -> str:
    base = ALIASES.get(block.column, block.column)
    return f"{base}_rel_l2" if block.shared_scale else f"{base}_rel"


def per_sample_error(block: Block, pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """One relative error per sample, of the kind documented for the block's shape."""
    pred = pred.reshape(len(pred), -1)
    true = true.reshape(len(true), -1)
    if block.shared_scale:
        norm = np.linalg.norm(true, axis=1)
        return np.linalg.norm(pred - true, axis=1) / np.where(norm > 0, norm, np.nan)
    if block.width == 1:
        return np.abs(pred - true)[:, 0] / np.abs(true)[:, 0]
    scale = np.mean(np.abs(true))
    return np.mean(np.abs(pred - true), axis=1) / scale


def heldout_errors(blocks: tuple[Block, ...], pred: Columns, true: Columns) -> dict:
    """``{key: mean relative error}`` plus per-segment MAE and the p95 of each error."""
    out: dict = {}
    for block in blocks:
        err = per_sample_error(block, pred[block.column], true[block.column])
        key = metric_key(block)
        out[key] = float(np.nanmean(err))
        out[f"{key}_p95"] = float(np.nanpercentile(err, 95))
        if block.width > 1 and not block.shared_scale:
            mae = np.mean(np.abs(pred[block.column] - true[block.column]), axis=0)
            out[f"{block.column}_mae_per_segment"] = [float(v) for v in mae]
    return out


def region_errors(
    input_blocks: tuple[Block, ...], inputs: Columns, headline: np.ndarray, n_bins: int = 3
) -> dict:
    """Mean headline error in each tercile of each scalar input, and the worst one."""
    regions = {}
    worst = None
    for block in input_blocks:
        if block.width != 1:
            continue
        value = np.asarray(inputs[block.column], dtype=float).ravel()
        edges = np.unique(np.quantile(value, np.linspace(0, 1, n_bins + 1)))
        if len(edges) < 2:
            continue  # constant over the held-out set: no region to speak of
        which = np.clip(np.searchsorted(edges, value, side="right") - 1, 0, len(edges) - 2)
        bins = []
        for k in range(len(edges) - 1):
            mask = which == k
            if not mask.any():
                continue
            entry = {
                "lo": float(edges[k]),
                "hi": float(edges[k + 1]),
                "n": int(mask.sum()),
                "error": float(np.nanmean(headline[mask])),
            }
            bins.append(entry)
            if worst is None or entry["error"] > worst["error"]:
                worst = {"input": block.column, **entry}
        regions[block.column] = bins
    return {"by_input": regions, "weakest": worst}
