"""``trunklab surrogate train|eval``: torch surrogates trained on sweep databases.

- ``train --db DIR --model NAME --out CKPT_DIR [--epochs N] [--seed S] [--json OUT]``
- ``eval --ckpt CKPT_DIR --db DIR --json OUT`` (held-out errors, speedup over the physics)

Both verify the database against its ledger and card before any work and check their output
paths first. ``eval`` treats the checkpoint as an input: it writes only ``--json`` (and the
plot, beside it by default), each to a temporary sibling renamed into place.

Registration is cheap: torch and the surrogates package load only when a command runs.
"""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

from trunklab.datagen.families import FAMILIES

# Each model family names the surrogates trained on its databases (trunklab.datagen.families).
SURROGATES = tuple(name for f in FAMILIES.values() for name in f.surrogates)


def register(subparsers) -> None:
    parser = subparsers.add_parser("surrogate", help="train and evaluate torch surrogates")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)

    train = actions.add_parser("train", help="train a surrogate on a sweep database")
    train.add_argument("--db", required=True, help="sweep database directory")
    train.add_argument("--model", required=True, choices=SURROGATES)
    train.add_argument("--out", required=True, help="checkpoint directory to write")
    train.add_argument("--epochs", type=int, help="maximum epochs (early stopping may end sooner)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--json", help="write the training metrics to this file")
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(func=_train)

    evaluate = actions.add_parser("eval", help="held-out metrics and speed against the physics")
    evaluate.add_argument("--ckpt", required=True, help="checkpoint directory")
    evaluate.add_argument("--db", required=True, help="sweep database directory")
    evaluate.add_argument("--json", required=True, help="write the metrics to this file")
    evaluate.add_argument("--plot", help="PNG path (default: beside --json)")
    evaluate.set_defaults(func=_eval)


def _write_json(path: str, payload: dict) -> None:
    from trunklab.datagen.io.preflight import write_error
    from trunklab.datagen.io.shards import write_atomic_bytes

    out = Path(path)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomic_bytes(out, json.dumps(payload, indent=2).encode())
    except OSError as exc:
        raise write_error("--json", out, exc) from None


def _train(args) -> int:
    from trunklab.datagen.atomic_output import check_output_file
    from trunklab.surrogates import train_surrogate
    from trunklab.surrogates.train import check_checkpoint_out

    check_checkpoint_out(args.out)
    if args.json:
        check_output_file(args.json, "--json")
    metrics = train_surrogate(
        args.db, args.model, args.out, epochs=args.epochs, seed=args.seed, progress=not args.quiet
    )
    summary = {k: v for k, v in metrics.items() if k != "history"}
    if args.json:
        _write_json(args.json, metrics)
    print(json.dumps(summary, indent=2))
    return 0


def _eval(args) -> int:
    from trunklab.datagen.atomic_output import check_output_file
    from trunklab.surrogates import evaluate_surrogate
    from trunklab.surrogates.evaluate import jsonable

    plot = args.plot or str(Path(args.json).with_suffix(".png"))
    check_output_file(args.json, "--json")
    check_output_file(plot, "--plot")
    staged_plot = Path(plot).with_name(f".{Path(plot).name}.{os.getpid()}.tmp.png")
    from trunklab.datagen.io.preflight import write_error

    try:
        try:
            result = evaluate_surrogate(args.ckpt, args.db, plot_path=staged_plot)
            result["plot"] = plot
            os.replace(staged_plot, plot)
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT) and not staged_plot.exists():
                raise
            raise write_error("--plot", plot, exc) from None
        _write_json(args.json, jsonable(result))  # last: the JSON says the run succeeded
    finally:
        staged_plot.unlink(missing_ok=True)
    print(json.dumps({"heldout": result["heldout"], "speedup_vs_physics": result["speedup_vs_physics"]}, indent=2))
    return 0
