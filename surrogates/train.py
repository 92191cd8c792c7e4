"""Train one surrogate on one sweep database and write its checkpoint directory.

Seeded and deterministic: the same database, surrogate, seed and device give the same
weights bit for bit (``torch.manual_seed``, deterministic algorithms, a numpy generator for
every shuffle). CPU by default, CUDA when present. The loss is the mean squared error of the
normalised outputs, each output block weighted equally unless the spec says otherwise, so it
is a sum of relative errors. Early stopping keeps the weights of the best validation epoch
and stops after ``patience`` epochs without improvement. The training split is streamed each
epoch unless it fits in ``cache_limit_bytes``; then it is kept in memory (same result,
faster).

Before any work the output is checked (:func:`check_checkpoint_out`: a folder this process
may write, empty or holding a checkpoint, never some other folder) and the database is
verified against its ledger and card; the checkpoint is written whole or not at all
(:func:`trunklab.surrogates.checkpoint.save_checkpoint`).
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from trunklab.surrogates.basis import fit_output_basis, reduced_weights
from trunklab.surrogates.checkpoint import Surrogate, save_checkpoint
from trunklab.surrogates.data import encode, iter_columns, iter_minibatches, load_split, split_for
from trunklab.surrogates.data import split_statistics
from trunklab.surrogates.database import open_database
from trunklab.surrogates.features import block_slices
from trunklab.surrogates.metrics import heldout_errors
from trunklab.surrogates.models import build_spec
from trunklab.surrogates.models.network import SurrogateNet

EpochCallback = Callable[[int, float, float], None]

#: Epoch budgets per surrogate; early stopping usually ends sooner.
DEFAULT_EPOCHS = {
    "human-forward": 600,
    "human-inverse": 400,
    "elephant-forward": 400,
    "elephant-inverse": 400,
}


MAX_SEED = 2**32 - 1  # numpy and torch both take it; a negative seed neither
MAX_EPOCHS = 1_000_000


def check_checkpoint_out(out_dir) -> None:
    """``--out`` may be created, or is empty, or holds a checkpoint (which is replaced whole
    when training succeeds); anything else is refused before any work."""
    from trunklab.datagen.errors import InputError
    from trunklab.datagen.io.preflight import check_output_dir

    out = Path(out_dir)
    check_output_dir(out, "--out", staged_beside=True)
    if out.is_dir() and any(out.iterdir()) and not (out / "config.json").is_file():
        raise InputError(f"--out {out}: not empty and holds no checkpoint; choose another --out")


@dataclass(frozen=True)
class TrainConfig:
    epochs: int = 400
    batch_size: int = 128
    learning_rate: float = 2e-3
    min_learning_rate: float = 2e-5
    weight_decay: float = 1e-6
    patience: int = 60
    seed: int = 0
    val_fraction: float = 0.15
    test_fraction: float = 0.15
    cache_limit_bytes: int = 512 * 2**20
    # CPU threads for torch. These networks are small: intra-op threads mostly wait for each
    # other (15x slower measured with 2 threads on a busy 2-core machine), and results are
    # only bitwise reproducible at a fixed thread count.
    cpu_threads: int = 1


def pick_device() -> str:
    return "cuda" if torch.cuda.is_available() else "cpu"


class _Feed:
    """The training and validation rows as float32 tensors in the network's coordinates
    (normalised inputs; normalised outputs in the reduced basis): kept in memory when the
    two splits fit in ``cache_limit_bytes``, else streamed from the database each epoch."""

    def __init__(self, db, spec, fractions, counts, input_norm, output_norm, basis, cfg, device):
        self.db, self.spec, self.fractions, self.cfg, self.device = db, spec, fractions, cfg, device
        self.input_norm, self.output_norm, self.basis = input_norm, output_norm, basis
        row_bytes = 8 * (spec.n_inputs + len(basis))
        self.cached = (counts["train"] + counts["val"]) * row_bytes <= cfg.cache_limit_bytes
        if self.cached:
            self.train_x, self.train_y = self.tensors(*load_split(db, spec, "train", fractions)[:2])
            self.val_x, self.val_y = self.tensors(*load_split(db, spec, "val", fractions)[:2])

    def tensors(self, x, y):
        return (
            torch.as_tensor(self.input_norm.apply(x), dtype=torch.float32, device=self.device),
            torch.as_tensor(self.output_norm.apply(y) @ self.basis.T, dtype=torch.float32, device=self.device),
        )

    def train_batches(self, rng):
        if self.cached:
            perm = torch.as_tensor(rng.permutation(len(self.train_x)), device=self.device)
            for start in range(0, len(perm), self.cfg.batch_size):
                idx = perm[start : start + self.cfg.batch_size]
                yield self.train_x[idx], self.train_y[idx]
        else:
            for x, y in iter_minibatches(self.db, self.spec, self.fractions, rng, self.cfg.batch_size):
                yield self.tensors(x, y)

    def val_batches(self):
        if self.cached:
            yield self.val_x, self.val_y
        else:
            for columns in iter_columns(self.db, self.spec, "val", self.fractions):
                yield self.tensors(*encode(self.spec, columns))


@dataclass
class _Fit:
    history: dict
    best_val_loss: float
    best_epoch: int
    seconds: float


@contextmanager
def _deterministic_torch(threads: int):
    """Deterministic algorithms and a fixed thread count inside; the caller's settings after."""
    previous_determinism = torch.are_deterministic_algorithms_enabled()
    previous_threads = torch.get_num_threads()
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(previous_determinism)
        torch.set_num_threads(previous_threads)


def _fit(net, feed: _Feed, weights, cfg: TrainConfig, rng, bar, on_epoch) -> _Fit:
    """AdamW with a cosine schedule; early stopping keeps the best validation epoch's weights
    (loaded into ``net`` on return)."""
    optimiser = torch.optim.AdamW(net.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=cfg.epochs, eta_min=cfg.min_learning_rate)
    history = {"train_loss": [], "val_loss": []}
    best = (np.inf, 0, None)
    started = time.perf_counter()
    for epoch in range(1, cfg.epochs + 1):
        net.train()
        total, n = 0.0, 0
        for x, y in feed.train_batches(rng):
            optimiser.zero_grad()
            loss = _loss(net(x), y, weights)
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(x)
            n += len(x)
        schedule.step()
        train_loss = total / max(n, 1)
        val_loss = _evaluate_loss(net, feed.val_batches(), weights)
        history["train_loss"].append(train_loss)
        history["val_loss"].append(val_loss)
        if on_epoch is not None:
            on_epoch(epoch, train_loss, val_loss)
        if val_loss < best[0]:
            best = (val_loss, epoch, {k: v.detach().clone() for k, v in net.state_dict().items()})
        bar.update(1)
        bar.set_postfix(train=f"{train_loss:.2e}", val=f"{val_loss:.2e}")
        if epoch - best[1] >= cfg.patience:
            break
    bar.close()
    seconds = time.perf_counter() - started
    net.load_state_dict(best[2])
    net.eval()
    return _Fit(history, best[0], best[1], seconds)


def _checkpoint_config(model_name, cfg, fractions, db, device) -> dict:
    return {
        "surrogate": model_name,
        "train": asdict(cfg),
        "split": {"test_cut": fractions.test_cut, "val_cut": fractions.val_cut},
        "database": {
            "path": str(db.path),
            "model": db.model,
            "schema_version": db.schema_version,
            "content_sha256": db.content_sha256,
            "group_column": db.group_column,
        },
        "device": device,
        "torch_version": torch.__version__,
    }


def train_surrogate(
    db_dir,
    model_name: str,
    out_dir,
    epochs: int | None = None,
    seed: int = 0,
    progress: bool = True,
    on_epoch: EpochCallback | None = None,
    config: TrainConfig | None = None,
) -> dict:
    """Train ``model_name`` on the database at ``db_dir``; write the checkpoint to ``out_dir``.

    ``on_epoch(epoch, train_loss, val_loss)`` is called after every epoch (e.g. to log the
    loss curves to Rerun). Returns the metrics written to ``out_dir/metrics.json``.
    """
    cfg = config or TrainConfig()
    if epochs is None:
        epochs = DEFAULT_EPOCHS.get(model_name, cfg.epochs)
    from trunklab.datagen.errors import InputError

    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"--seed {seed}: expected an integer in [0, 2**32 - 1]")
    cfg = replace(cfg, seed=seed, epochs=int(epochs))
    if not 1 <= cfg.epochs <= MAX_EPOCHS:
        raise InputError(f"--epochs {cfg.epochs}: must lie in [1, {MAX_EPOCHS}]")
    check_checkpoint_out(out_dir)
    db = open_database(db_dir, verify=True)
    spec = build_spec(model_name, db)
    fractions = split_for(db, cfg.val_fraction, cfg.test_fraction)
    input_norm, output_norm, counts = split_statistics(db, spec, fractions)
    basis, basis_report = fit_output_basis(db, spec, fractions, output_norm)
    device = pick_device()

    with _deterministic_torch(cfg.cpu_threads):
        torch.manual_seed(cfg.seed)
        rng = np.random.default_rng(cfg.seed)
        net = SurrogateNet(spec.n_inputs, len(basis), spec.hidden).to(device)
        # Trained in the reduced coordinates of the output basis (trunklab.surrogates.basis).
        weights = torch.as_tensor(reduced_weights(basis, _column_weights(spec)),
                                  dtype=torch.float32, device=device)
        feed = _Feed(db, spec, fractions, counts, input_norm, output_norm, basis, cfg, device)
        fitted = _fit(net, feed, weights, cfg, rng, _progress(cfg.epochs, f"train {model_name}", progress),
                      on_epoch)
        surrogate = Surrogate(spec=spec, net=net, input_norm=input_norm, output_norm=output_norm,
                              output_basis=basis,
                              config=_checkpoint_config(model_name, cfg, fractions, db, device))
        _, _, raw_test = load_split(db, spec, "test", fractions)
        test_errors = heldout_errors(spec.outputs, surrogate.predict(raw_test), raw_test)
    metrics = {
        "surrogate": model_name,
        "rows": counts,
        "epochs_run": len(fitted.history["val_loss"]),
        "best_epoch": fitted.best_epoch,
        "best_val_loss": fitted.best_val_loss,
        "train_seconds": fitted.seconds,
        "device": device,
        "cached_in_memory": feed.cached,
        "output_basis": basis_report,
        "heldout": test_errors,
        "history": fitted.history,
    }
    try:
        save_checkpoint(Path(out_dir), surrogate, metrics)
    except OSError as exc:
        from trunklab.datagen.io.preflight import write_error

        raise write_error("--out", out_dir, exc, "the previous checkpoint, if any, is unchanged") from None
    return metrics


def _column_weights(spec) -> np.ndarray:
    """Per output column: block weight / block width, normalised to sum to 1."""
    w = np.zeros(spec.n_outputs)
    for block, sl in zip(spec.outputs, block_slices(spec.outputs)):
        w[sl] = spec.output_weights.get(block.column, 1.0) / block.width
    return w / w.sum()


def _loss(pred: torch.Tensor, target: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    return (((pred - target) ** 2) * weights).sum(dim=1).mean()


def _evaluate_loss(net, batches, weights) -> float:
    net.eval()
    total, n = 0.0, 0
    with torch.no_grad():
        for x, y in batches:
            total += float(_loss(net(x), y, weights)) * len(x)
            n += len(x)
    return total / max(n, 1)


def _progress(total: int, desc: str, enabled: bool):
    from trunklab.datagen.progress import progress_bar

    return progress_bar(total=total, desc=desc, enabled=enabled, leave=False)
