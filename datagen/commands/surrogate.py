"""``trunklab surrogate train|eval``: torch surrogates trained on sweep databases.

- ``train --db DIR --model NAME --out CKPT_DIR [--epochs N] [--seed S] [--json OUT]``
- ``eval --ckpt CKPT_DIR --db DIR --json OUT`` (held-out errors, speedup over the physics)

Registration is cheap: torch and the surrogates package load only when a command runs.
"""

from __future__ import annotations

import json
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
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(payload, indent=2))


def _train(args) -> int:
    from trunklab.surrogates import train_surrogate

    metrics = train_surrogate(
        args.db, args.model, args.out, epochs=args.epochs, seed=args.seed, progress=not args.quiet
    )
    summary = {k: v for k, v in metrics.items() if k != "history"}
    if args.json:
        _write_json(args.json, metrics)
    print(json.dumps(summary, indent=2))
    return 0


def _eval(args) -> int:
    from trunklab.surrogates import evaluate_surrogate

    plot = args.plot or str(Path(args.json).with_suffix(".png"))
    result = evaluate_surrogate(args.ckpt, args.db, plot_path=plot)
    _write_json(args.json, result)
    print(json.dumps({"heldout": result["heldout"], "speedup_vs_physics": result["speedup_vs_physics"]}, indent=2))
    return 0
