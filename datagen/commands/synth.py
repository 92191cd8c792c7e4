"""``trunklab synth human|elephant --hidden EFFECT=STRENGTH|none [--hidden ...] [--noise ...] --seed S --out FILE [--effects MODULE_OR_FILE]``.

Writes synthetic measurements to FILE (.csv or .parquet) and the truth to
``<stem>.truth.json`` beside it. ``--noise`` is a scale factor on the documented realistic
instrument noise (1 = realistic, 0 = none) or ``laser_mm=..,load_cell_N=..,marker_mm=..``.
"""

from __future__ import annotations

from trunklab.datagen.commands import add_effects_option, load_effects_option
from trunklab.datagen.families import family_names


def register(subparsers) -> None:
    parser = subparsers.add_parser("synth", help="synthetic measurements with a hidden effect")
    parser.add_argument("model", choices=family_names())
    parser.add_argument("--hidden", required=True, action="append",
                        help="EFFECT=STRENGTH or none; repeat it to plant several effects together")
    parser.add_argument("--noise", default=None,
                        help="scale of the realistic noise, or laser_mm=..,load_cell_N=..,marker_mm=..")
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--out", required=True, help="measurement file (.csv or .parquet)")
    parser.add_argument("--subject", default="P1", help="human: the Table-1 subject (P1 or P2)")
    parser.add_argument("--trials", type=int, default=8, help="elephant: number of reaching trials")
    parser.add_argument("--force-levels", default=None, metavar="N,N,...",
                        help="human: peak push of each trial, N (default 60,80,100,120,140)")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="human: record length, s (default 2; the push is released halfway "
                             "through records shorter than 2.2 s)")
    parser.add_argument("--sample-rate-hz", type=float, default=None, help="human: default 2000")
    parser.add_argument("--reach-s", default=None, metavar="LO,HI",
                        help="elephant: range of the reach durations, s (default 1,3)")
    add_effects_option(parser)
    parser.set_defaults(func=_run)


def _run(args) -> int:
    load_effects_option(args)
    from trunklab.datagen.errors import InputError
    from trunklab.datagen.measurements.synthesize import synthesize, truth_path

    options = {}
    if args.model == "human":
        from trunklab.datagen.human import SUBJECTS

        if args.subject not in SUBJECTS:
            raise InputError(f"--subject {args.subject!r}: known subjects {', '.join(SUBJECTS)}")
        options["subject"] = args.subject
        options["protocol"] = _human_protocol(args)
    else:
        if args.trials < 2:
            raise InputError("--trials must be at least 2 (one is held out)")
        options["n_trials"] = args.trials
        if args.reach_s is not None:
            lo, hi = _numbers("--reach-s", args.reach_s, count=2)
            if not 0.2 <= lo <= hi:
                raise InputError(f"--reach-s {args.reach_s}: expected 0.2 <= LO <= HI seconds")
            options["duration_range_s"] = (lo, hi)
    out = synthesize(args.model, args.hidden, args.noise, args.seed, args.out, **options)
    print(f"wrote {out} (truth: {truth_path(out).name})")
    return 0


def _numbers(flag: str, text: str, count: int | None = None) -> list[float]:
    import math

    from trunklab.datagen.errors import InputError

    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{flag} {text!r}: expected comma-separated numbers") from None
    if not all(math.isfinite(v) for v in values) or (count is not None and len(values) != count):
        raise InputError(f"{flag} {text!r}: expected {count or 'some'} finite numbers")
    return values


def _human_protocol(args):
    import math

    from trunklab.datagen.errors import InputError
    from trunklab.datagen.measurements.synth_human import HumanProtocol

    default = HumanProtocol()
    levels = default.force_levels_N if args.force_levels is None else tuple(_numbers("--force-levels", args.force_levels))
    duration = default.duration_s if args.duration_s is None else args.duration_s
    rate = default.sample_rate_hz if args.sample_rate_hz is None else args.sample_rate_hz
    if len(levels) < 3 or not all(0.0 < f <= 500.0 for f in levels):
        raise InputError("--force-levels: at least three pushes in (0, 500] N (two fitted, one held out)")
    if not (math.isfinite(duration) and 0.5 <= duration <= 20.0):
        raise InputError(f"--duration-s {duration!r}: expected 0.5 to 20 s")
    if not (math.isfinite(rate) and 200.0 <= rate <= 20000.0):
        raise InputError(f"--sample-rate-hz {rate!r}: expected 200 to 20000 Hz")
    return HumanProtocol(force_levels_N=levels, duration_s=duration, sample_rate_hz=rate,
                         release_s=min(default.release_s, 0.5 * duration))
