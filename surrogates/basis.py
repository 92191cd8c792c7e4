"""Low-rank output basis: a network predicts a few coefficients, one matmul gives the series.

Contract: :func:`fit_output_basis` returns a matrix ``W`` (n_reduced, n_outputs) with
orthonormal rows such that the normalised outputs are ``y ≈ r @ W`` for reduced outputs
``r = y @ W.T``. A scalar output column keeps one row of the identity (it passes through
unchanged); a time-series block (``shared_scale``) of a spec with ``series_rank > 0`` is
replaced by the leading right singular vectors of the training split's normalised series
(principal components), as many as it takes for the projection of the training rows to
reach ``series_tolerance`` relative L2 error, at most ``series_rank``.

Why it is exact to train in the reduced space: within a series block every column has the
same normalised scale and the same loss weight, and the rows of ``W`` are orthonormal, so the
weighted squared error of ``r @ W`` equals the weighted squared error of ``r`` in the reduced
coordinates plus the projection residual, a constant the network cannot change. The loss
weight of a reduced column is ``(W**2) @ weights`` (:func:`reduced_weights`).

The basis is fitted on at most ``max_rows`` training rows read in stream order (a bounded
buffer: the database need not fit in memory); a few thousand responses span the family.
"""

from __future__ import annotations

import numpy as np

from trunklab.surrogates.data import SampleSplit, encode, iter_columns
from trunklab.surrogates.database import Database
from trunklab.surrogates.features import Normaliser, block_slices
from trunklab.surrogates.models.base import SurrogateSpec


def fit_output_basis(db: Database, spec: SurrogateSpec, fractions: SampleSplit,
                     output_norm: Normaliser, max_rows: int = 2048) -> tuple[np.ndarray, dict]:
    """``W`` (n_reduced, n_outputs) and, per reduced block, its rank and training residual."""
    slices = block_slices(spec.outputs)
    reduced = [b.shared_scale and spec.series_rank > 0 for b in spec.outputs]
    samples: list[np.ndarray] = []
    held = 0
    if any(reduced):
        for columns in iter_columns(db, spec, "train", fractions):
            _, y = encode(spec, columns)
            samples.append(y[: max_rows - held])
            held += len(samples[-1])
            if held >= max_rows:
                break
    encoded = np.concatenate(samples) if samples else np.zeros((0, spec.n_outputs))
    normalised = output_norm.apply(encoded)
    rows: list[np.ndarray] = []
    report: dict = {}
    for block, sl, is_reduced in zip(spec.outputs, slices, reduced):
        if not is_reduced:
            for col in range(sl.start, sl.stop):
                row = np.zeros(spec.n_outputs)
                row[col] = 1.0
                rows.append(row)
            continue
        vectors, rank, residual = _principal_components(
            normalised[:, sl], encoded[:, sl], output_norm.scale[sl], spec.series_rank,
            spec.series_tolerance)
        for v in vectors[:rank]:
            row = np.zeros(spec.n_outputs)
            row[sl] = v
            rows.append(row)
        report[block.column] = {"rank": int(rank), "width": block.width,
                                "train_projection_rel_l2": residual, "fit_rows": int(len(encoded))}
    return np.stack(rows), report


def _principal_components(z: np.ndarray, encoded: np.ndarray, scale: np.ndarray,
                          max_rank: int, tolerance: float):
    """Leading right singular vectors of z, the rank reaching ``tolerance`` (mean relative L2
    error of the encoded rows' projection, the quantity the series target is on)."""
    _, _, vt = np.linalg.svd(z, full_matrices=False)
    vt = vt[: max(1, min(max_rank, len(vt)))]
    norms = np.maximum(np.linalg.norm(encoded, axis=1), 1e-300)
    # Orthonormal basis: the squared residual after k components is |z|^2 minus the first
    # k squared coefficients; a series block has one shared scale back to encoded units.
    left = np.sum(z**2, axis=1, keepdims=True) - np.cumsum((z @ vt.T) ** 2, axis=1)
    residual = np.mean(np.sqrt(np.maximum(left, 0.0)) * float(scale[0]) / norms[:, None], axis=0)
    below = np.flatnonzero(residual <= tolerance)
    rank = int(below[0]) + 1 if below.size else len(vt)
    return vt, rank, float(residual[rank - 1])


def reduced_weights(basis: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Loss weight of each reduced column: its row of ``basis`` squared, times the weights."""
    return (basis**2) @ weights


class Expansion:
    """Reduced network outputs → physical output columns, under torch.

    A block with fewer basis rows than columns (a series in its basis) is one float32 matmul,
    with the normalisation folded into the matrix and, when its only transform is
    ``per:COL``, the division undone inside the same matmul: ``y = f (c @ B + m) =
    [f c, f] @ [B; m]``, so the 4000 samples of a series are written once. All other blocks
    together are one small float64 matmul, then decoded as in
    :func:`trunklab.surrogates.features.decode_blocks`.
    """

    def __init__(self, basis: np.ndarray, output_norm: Normaliser, blocks, device="cpu"):
        import torch

        self.series, rest_blocks, rest_cols = [], [], []
        for block, sl in zip(blocks, block_slices(blocks)):
            rows = np.flatnonzero(np.any(basis[:, sl] != 0.0, axis=1))
            steps = block.steps
            if len(rows) < block.width and (steps == () or (len(steps) == 1 and steps[0].startswith("per:"))):
                stacked = np.vstack([basis[rows][:, sl] * output_norm.scale[sl][None, :],
                                     output_norm.mean[sl][None, :]])
                self.series.append((block.column, torch.as_tensor(rows, device=device),
                                    torch.as_tensor(stacked, dtype=torch.float32, device=device),
                                    steps[0][4:] if steps else None))
            else:
                rest_blocks.append(block)
                rest_cols.extend(range(sl.start, sl.stop))
        self.rest_blocks = tuple(rest_blocks)
        cols = np.asarray(rest_cols, dtype=int)
        rows = np.flatnonzero(np.any(basis[:, cols] != 0.0, axis=1)) if len(cols) else np.zeros(0, int)
        self.rest_rows = torch.as_tensor(rows, device=device)
        sub = basis[rows][:, cols]
        # Outputs outside any basis have identity rows: a scale, not a (dense) matmul.
        self.rest_identity = sub.shape[0] == sub.shape[1] and np.array_equal(sub, np.eye(len(sub)))
        matrix = output_norm.scale[cols] if self.rest_identity else sub * output_norm.scale[cols][None, :]
        self.rest_matrix = torch.as_tensor(matrix, dtype=torch.float64, device=device)
        self.rest_mean = torch.as_tensor(output_norm.mean[cols], dtype=torch.float64, device=device)

    def decode(self, reduced, columns) -> dict:
        import torch

        from trunklab.surrogates.features import decode_blocks

        out = {}
        for column, rows, matrix, per in self.series:
            coef = reduced[:, rows]
            factor = (torch.as_tensor(np.asarray(columns[per], dtype=np.float32), device=coef.device)[:, None]
                      if per else torch.ones((len(coef), 1), dtype=coef.dtype, device=coef.device))
            out[column] = torch.mm(torch.cat([coef * factor, factor], dim=1), matrix).cpu().numpy()
        if self.rest_blocks:
            rest = reduced[:, self.rest_rows].double()
            encoded = (torch.addcmul(self.rest_mean, rest, self.rest_matrix) if self.rest_identity
                       else torch.addmm(self.rest_mean, rest, self.rest_matrix))
            out.update(decode_blocks(self.rest_blocks, encoded.cpu().numpy(), columns))
        return out
