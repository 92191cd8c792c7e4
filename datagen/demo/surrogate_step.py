"""Demo step: train one small surrogate on a demo database and check it on held-out rows.

Contract: ``surrogate_step(name, model)`` returns a step that trains surrogate ``name``
(e.g. ``human-forward``) on ``ctx.artifacts["db_<model>"]`` for a few epochs (``EPOCHS``;
the demo's surrogates are small by design), streams its loss curves into the demo recording
as it trains, evaluates it on the held-out split (relative errors and the measured speed-up
over the physics), logs surrogate against physics for every scalar output, and saves a loss
curve plot. The checkpoint goes to ``DIR/surrogates/<name>``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.demo.report import MARKDOWN_KEY
from trunklab.datagen.demo.steps import DemoContext

EPOCHS = {"quick": 40, "full": 150}


def _loss_png(path: Path, name: str, history: dict) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 3.2), dpi=110)
    for key, label in (("train_loss", "train"), ("val_loss", "validation")):
        values = history.get(key) or []
        ax.semilogy(np.arange(1, len(values) + 1), values, label=label)
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss (weighted MSE, normalised outputs)")
    ax.set_title(f"{name}: training")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _scalar_columns(truth: dict, prediction: dict) -> list[str]:
    return [name for name, value in prediction.items()
            if name in truth and np.ndim(value) == 1 and np.issubdtype(np.asarray(value).dtype, np.number)]


def surrogate_step(name: str, model: str):
    def step(ctx: DemoContext) -> dict:
        from trunklab.surrogates.evaluate import evaluate_surrogate
        from trunklab.surrogates.train import train_surrogate

        from trunklab.datagen.viz.surrogate import epoch_logger, log_surrogate_vs_physics

        db = ctx.artifacts[f"db_{model}"]
        ckpt = ctx.out_dir / "surrogates" / name
        metrics = train_surrogate(db, name, ckpt, epochs=EPOCHS["quick" if ctx.quick else "full"],
                                  seed=ctx.seed, progress=ctx.progress,
                                  on_epoch=epoch_logger(ctx.stream, name))
        evaluation = evaluate_surrogate(ckpt, db, keep_arrays=True, plot_path=ctx.out_dir / f"eval_{name}.png",
                                        timing_repeats=1 if ctx.quick else 3)
        arrays = evaluation.pop("arrays")
        columns = _scalar_columns(arrays["truth"], arrays["prediction"])
        if columns:
            log_surrogate_vs_physics(
                ctx.stream, name,
                np.column_stack([np.asarray(arrays["truth"][c], float) for c in columns]),
                np.column_stack([np.asarray(arrays["prediction"][c], float) for c in columns]),
                columns,
            )
        ctx.artifacts[f"ckpt_{name}"] = ckpt
        ctx.figures.append((f"{name}: loss curves", _loss_png(ctx.out_dir / f"loss_{name}.png", name,
                                                               metrics.get("history", {}))))
        if evaluation.get("plot"):
            ctx.figures.append((f"{name}: surrogate against physics (held out)", Path(evaluation["plot"])))
        heldout = evaluation.get("heldout") or {}
        scalars = {k: v for k, v in heldout.items() if isinstance(v, (int, float)) and not k.endswith("_p95")}
        table = [f"Held-out relative errors ({evaluation.get('n_heldout')} rows the network never saw; "
                 f"mean over rows, 95th percentile beside it):", "",
                 "| output | relative error | p95 |", "|---|---|---|"]
        table += [f"| {k} | {v:.3g} | {heldout.get(k + '_p95', float('nan')):.3g} |" for k, v in scalars.items()]
        return {
            MARKDOWN_KEY: table,
            "checkpoint": str(ckpt),
            "epochs_run": metrics.get("epochs_run"),
            "best_val_loss": metrics.get("best_val_loss"),
            "n_heldout": evaluation.get("n_heldout"),
            "heldout": evaluation.get("heldout"),
            "speedup_vs_physics": evaluation.get("speedup_vs_physics"),
        }

    return step
