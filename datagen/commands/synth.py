"""``trunklab synth human|elephant --hidden EFFECT=STRENGTH|none [--noise ...] --seed S --out FILE``.

Writes synthetic measurements to FILE (.csv or .parquet) and the truth to
``<stem>.truth.json`` beside it. ``--noise`` is a scale factor on the documented realistic
instrument noise (1 = realistic, 0 = none) or ``laser_mm=..,load_cell_N=..,marker_mm=..``.
"""

from __future__ import annotations


def register(subparsers) -> None:
    parser = subparsers.add_parser("synth", help="synthetic measurements with a hidden effect")
    parser.add_argument("model", choices=("human", "elephant"))
    parser.add_argument("--hidden", required=True, help="EFFECT=STRENGTH or none")
    parser.add_argument("--noise", default=None,
                        help="scale of the realistic noise, or laser_mm=..,load_cell_N=..,marker_mm=..")
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--out", required=True, help="measurement file (.csv or .parquet)")
    parser.add_argument("--subject", default="P1", help="human: the Table-1 subject (P1 or P2)")
    parser.add_argument("--trials", type=int, default=8, help="elephant: number of reaching trials")
    parser.set_defaults(func=_run)


def _run(args) -> int:
    from datagen.errors import InputError
    from datagen.measurements.synthesize import synthesize, truth_path

    options = {}
    if args.model == "human":
        from datagen.human import SUBJECTS

        if args.subject not in SUBJECTS:
            raise InputError(f"--subject {args.subject!r}: known subjects {', '.join(SUBJECTS)}")
        options["subject"] = args.subject
    else:
        if args.trials < 2:
            raise InputError("--trials must be at least 2 (one is held out)")
        options["n_trials"] = args.trials
    out = synthesize(args.model, args.hidden, args.noise, args.seed, args.out, **options)
    print(f"wrote {out} (truth: {truth_path(out).name})")
    return 0
