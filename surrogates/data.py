"""Parquet → numpy → torch, streamed shard by shard; the train/val/test split is by sample.

The split hashes the database's group column (``subject_id`` or ``trunk_id`` when the sweep
has one, else ``sample_id``) with BLAKE2b into [0, 1): a sample is in ``test`` when its hash is
below ``test_cut``, in ``val`` when below ``val_cut``, else in ``train``. The cuts are placed
between the sorted hashes of the database's samples (:func:`split_for`) so that even a small
database gets the asked-for share of samples, at least one, in each held-out split; they are
saved with the model, so evaluation re-derives exactly the same held-out samples. Membership
depends on the id alone, never on seed, shard layout or row order, and all rows of one
sample (its force levels, its stiffness cases) land in the same split. Only rows with
``status == "ok"`` are read.

Nothing here loads a whole database: :func:`iter_columns` yields one record batch at a time,
the normalisation statistics are streamed sums, and :func:`iter_minibatches` shuffles within a
bounded buffer of rows.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Iterator

import numpy as np
import pyarrow as pa
import pyarrow.dataset as ds

from trunklab.datagen.errors import InputError
from trunklab.surrogates.database import Database
from trunklab.surrogates.features import Columns, Normaliser, RunningMoments, encode_blocks
from trunklab.surrogates.models.base import SurrogateSpec

SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class SampleSplit:
    """Hash cuts: test below ``test_cut``, validation below ``val_cut``, training above."""

    test_cut: float = 0.15
    val_cut: float = 0.30

    def codes(self, groups: np.ndarray) -> np.ndarray:
        """0 train, 1 val, 2 test for each group id."""
        u = np.array([_unit_hash(g) for g in groups], dtype=np.float64)
        return np.where(u < self.test_cut, 2, np.where(u < self.val_cut, 1, 0))


def split_for(db: Database, val_fraction: float, test_fraction: float) -> SampleSplit:
    """Cuts that put round(fraction × samples), at least one, into each held-out split."""
    hashes = set()
    for batch in db.dataset().to_batches(columns=[db.group_column], filter=ds.field("status") == "ok"):
        hashes.update(_unit_hash(g) for g in batch.column(0).to_numpy(zero_copy_only=False))
    u = np.sort(np.fromiter(hashes, dtype=np.float64))
    n = len(u)
    n_test = max(1, int(round(test_fraction * n)))
    n_val = max(1, int(round(val_fraction * n)))
    if n < n_test + n_val + 1:
        raise InputError(
            f"--db {db.path}: {n} usable samples (by {db.group_column}); a train, a validation "
            f"and a test split need at least 3, so a split would be empty"
        )
    cut = lambda k: float(0.5 * (u[k - 1] + u[k]))  # noqa: E731 - midway between two samples
    return SampleSplit(test_cut=cut(n_test), val_cut=cut(n_test + n_val))


def _unit_hash(value) -> float:
    digest = hashlib.blake2b(str(value).encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big") / 2.0**64


def _to_numpy(array: pa.Array, width: int) -> np.ndarray:
    if isinstance(array, pa.ChunkedArray):
        array = array.combine_chunks()
    if pa.types.is_fixed_size_list(array.type):
        values = array.flatten().to_numpy(zero_copy_only=False)
        out = np.asarray(values, dtype=np.float64).reshape(len(array), width)
    else:
        out = np.asarray(array.to_numpy(zero_copy_only=False), dtype=np.float64)
    return out


def iter_columns(
    db: Database,
    spec: SurrogateSpec,
    split: str,
    fractions: SampleSplit,
    batch_rows: int = 8192,
    fragment_order: np.ndarray | None = None,
    extra: tuple[str, ...] = (),
) -> Iterator[Columns]:
    """The spec's columns (and ``extra`` numeric ones) of one split, one record batch at a
    time, as float64 arrays."""
    code = SPLITS.index(split)
    names = list(dict.fromkeys([*spec.columns, *extra]))
    fragments = list(db.dataset().get_fragments())
    order = range(len(fragments)) if fragment_order is None else fragment_order
    for i in order:
        fragment = fragments[int(i) % len(fragments)]
        scanner = ds.Scanner.from_fragment(
            fragment,
            schema=db.schema,
            columns=list(dict.fromkeys([*names, db.group_column])),
            filter=ds.field("status") == "ok",
            batch_size=batch_rows,
        )
        for batch in scanner.to_batches():
            if batch.num_rows == 0:
                continue
            groups = batch.column(db.group_column).to_numpy(zero_copy_only=False)
            keep = fractions.codes(groups) == code
            columns = {name: _to_numpy(batch.column(name), db.width(name)) for name in names}
            for name in spec.zero_columns:
                keep &= columns[name] == 0.0
            if not keep.any():
                continue
            columns = {name: value[keep] for name, value in columns.items()}
            columns["_group"] = groups[keep]
            yield columns


def encode(spec: SurrogateSpec, columns: Columns) -> tuple[np.ndarray, np.ndarray]:
    """Input and output feature matrices; an ok row with a non-finite value is bad input."""
    x = encode_blocks(spec.inputs, columns)
    y = encode_blocks(spec.outputs, columns)
    for matrix, blocks in ((x, spec.inputs), (y, spec.outputs)):
        bad = ~np.isfinite(matrix).all(axis=0)
        if bad.any():
            start = 0
            for block in blocks:
                if bad[start : start + block.width].any():
                    raise InputError(
                        f"column {block.column!r}: non-finite or non-positive values in "
                        f"rows with status 'ok'"
                    )
                start += block.width
    return x, y


def split_statistics(
    db: Database, spec: SurrogateSpec, fractions: SampleSplit
) -> tuple[Normaliser, Normaliser, dict[str, int]]:
    """Normalisers from the training split, and the number of rows in each split."""
    moments_x = RunningMoments(spec.n_inputs)
    moments_y = RunningMoments(spec.n_outputs)
    counts = {}
    for split in SPLITS:
        n = 0
        for columns in iter_columns(db, spec, split, fractions):
            if split == "train":
                x, y = encode(spec, columns)
                moments_x.update(x)
                moments_y.update(y)
            n += len(columns["_group"])
        counts[split] = n
    for split in ("train", "val", "test"):
        if counts[split] == 0:
            raise InputError(
                f"--db {db.path}: the {split} split is empty ({sum(counts.values())} usable "
                f"rows; split by {db.group_column})"
            )
    return moments_x.normaliser(spec.inputs), moments_y.normaliser(spec.outputs), counts


def load_split(
    db: Database, spec: SurrogateSpec, split: str, fractions: SampleSplit,
    extra: tuple[str, ...] = (),
) -> tuple[np.ndarray, np.ndarray, Columns]:
    """A whole split in memory (for evaluation, or training when it fits the cache limit)."""
    xs, ys, raws = [], [], []
    for columns in iter_columns(db, spec, split, fractions, extra=extra):
        x, y = encode(spec, columns)
        xs.append(x)
        ys.append(y)
        raws.append(columns)
    if not xs:
        raise InputError(f"--db {db.path}: the {split} split is empty")
    raw = {k: np.concatenate([r[k] for r in raws]) for k in raws[0]}
    return np.concatenate(xs), np.concatenate(ys), raw


def iter_minibatches(
    db: Database,
    spec: SurrogateSpec,
    fractions: SampleSplit,
    rng: np.random.Generator,
    batch_size: int,
    buffer_rows: int = 65536,
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """One epoch of shuffled training minibatches, streamed with a bounded shuffle buffer."""
    n_fragments = len(list(db.dataset().get_fragments()))
    order = rng.permutation(n_fragments)
    buf_x: list[np.ndarray] = []
    buf_y: list[np.ndarray] = []
    held = 0

    def drain(final: bool):
        x = np.concatenate(buf_x)
        y = np.concatenate(buf_y)
        perm = rng.permutation(len(x))
        x, y = x[perm], y[perm]
        stop = len(x) if final else len(x) - len(x) % batch_size
        for start in range(0, stop, batch_size):
            yield x[start : start + batch_size], y[start : start + batch_size]
        return x[stop:], y[stop:]

    for columns in iter_columns(db, spec, "train", fractions, fragment_order=order):
        x, y = encode(spec, columns)
        buf_x.append(x)
        buf_y.append(y)
        held += len(x)
        if held >= buffer_rows:
            rest_x, rest_y = yield from drain(final=False)
            buf_x, buf_y, held = [rest_x], [rest_y], len(rest_x)
    if held:
        yield from drain(final=True)
