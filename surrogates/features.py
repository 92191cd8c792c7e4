"""Column blocks: how one database column becomes network features, and back.

A :class:`Block` names one column (scalar or fixed-size list) and a transform pipeline. The
transforms carry the physics the network should not have to learn:

- ``log``: positive quantities that vary over decades or whose error is relative (moduli,
  stiffness, mass, frequencies); a squared error in log space is a relative error.
- ``per:COL``: divide by another column of the same row. A linear structure responds in
  proportion to its load, so the T8 displacement per newton of peak force is what depends on
  the subject; the force level itself then only carries the (small) nonlinear part.

Encoding is ``f(column)``; decoding inverts it, reading the same row's other columns for
``per:``. A :class:`Normaliser` then centres and scales each block with statistics of the
training split; a ``shared_scale`` block (a time series) gets one scale for all its columns
so that the squared error of the block is its L2 error and early, near-zero samples of a
series are not blown up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Columns = dict[str, np.ndarray]  # column name → (n,) or (n, width) float64


@dataclass(frozen=True)
class Block:
    """One column of the database as a block of features."""

    column: str
    width: int = 1
    transform: str = ""  # steps separated by "|": "log", "per:COLUMN"
    shared_scale: bool = False

    @property
    def steps(self) -> tuple[str, ...]:
        return tuple(s for s in self.transform.split("|") if s)

    @property
    def needs(self) -> tuple[str, ...]:
        """Columns this block reads: its own and any ``per:`` divisor."""
        extra = tuple(s[4:] for s in self.steps if s.startswith("per:"))
        return (self.column, *extra)

    def encode(self, columns: Columns) -> np.ndarray:
        value = _as_2d(columns[self.column], self.width)
        for step in self.steps:
            value = _forward(step, value, columns)
        return value

    def decode(self, features: np.ndarray, columns: Columns) -> np.ndarray:
        """Physical values: (n,) for a scalar column, (n, width) for a list column."""
        value = np.asarray(features, dtype=np.float64).reshape(-1, self.width)
        for step in reversed(self.steps):
            value = _inverse(step, value, columns)
        return value[:, 0] if self.width == 1 else value


def _as_2d(value: np.ndarray, width: int) -> np.ndarray:
    return np.asarray(value, dtype=np.float64).reshape(len(value), width)


def _forward(step: str, value: np.ndarray, columns: Columns) -> np.ndarray:
    if step == "log":
        return np.log(value)
    if step.startswith("per:"):
        return value / _as_2d(columns[step[4:]], 1)
    raise ValueError(f"unknown transform step {step!r}")


def _inverse(step: str, value: np.ndarray, columns: Columns) -> np.ndarray:
    if step == "log":
        return np.exp(value)
    if step.startswith("per:"):
        return value * _as_2d(columns[step[4:]], 1)
    raise ValueError(f"unknown transform step {step!r}")


def encode_blocks(blocks: tuple[Block, ...], columns: Columns) -> np.ndarray:
    """All blocks side by side: (n, sum of widths)."""
    return np.concatenate([b.encode(columns) for b in blocks], axis=1)


def decode_blocks(blocks: tuple[Block, ...], features: np.ndarray, columns: Columns) -> Columns:
    """Split a feature matrix back into physical columns."""
    out, start = {}, 0
    for block in blocks:
        out[block.column] = block.decode(features[:, start : start + block.width], columns)
        start += block.width
    return out


def block_slices(blocks: tuple[Block, ...]) -> list[slice]:
    starts = np.cumsum([0] + [b.width for b in blocks])
    return [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])]


@dataclass(frozen=True)
class Normaliser:
    """z = (x − mean) / scale per feature column; saved with the model as plain arrays."""

    mean: np.ndarray
    scale: np.ndarray

    def apply(self, x: np.ndarray) -> np.ndarray:
        return (x - self.mean) / self.scale

    def undo(self, z: np.ndarray) -> np.ndarray:
        return z * self.scale + self.mean


class RunningMoments:
    """Streaming sums for per-column mean and variance (float64, one pass over shards)."""

    def __init__(self, width: int):
        self.count = 0
        self.total = np.zeros(width)
        self.total_sq = np.zeros(width)

    def update(self, x: np.ndarray) -> None:
        # Shift by the first batch's mean so the sum of squares does not cancel badly for
        # large-offset columns (moduli near 1e6 Pa before the log).
        if self.count == 0:
            self.shift = x.mean(axis=0)
        d = x - self.shift
        self.count += len(x)
        self.total += d.sum(axis=0)
        self.total_sq += (d * d).sum(axis=0)

    def normaliser(self, blocks: tuple[Block, ...]) -> Normaliser:
        if self.count == 0:
            raise ValueError("no rows to take statistics from")
        mean_d = self.total / self.count
        var = np.maximum(self.total_sq / self.count - mean_d**2, 0.0)
        mean = mean_d + self.shift
        scale = np.sqrt(var)
        for block, sl in zip(blocks, block_slices(blocks)):
            if block.shared_scale:
                scale[sl] = np.sqrt(var[sl].mean())
        # A constant column (one stiffness profile in the whole sweep) carries no
        # information; scale 1 keeps it finite instead of dividing by zero.
        floor = 1e-12 * np.maximum(np.abs(mean), 1.0)
        scale = np.where(scale > floor, scale, 1.0)
        return Normaliser(mean=mean, scale=scale)
