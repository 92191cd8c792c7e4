"""``trunklab synth human|elephant --hidden EFFECT=STRENGTH|none [--hidden ...] [--noise ...] --seed S --out FILE [--effects MODULE_OR_FILE]``.

Writes synthetic measurements to FILE (.csv or .parquet) and the truth to
``<stem>.truth.json`` beside it; an existing FILE or truth file is kept unless ``--force``
is given, and both are replaced together or not at all. ``--noise`` is a scale factor on the documented realistic
instrument noise (1 = realistic, 0 = none) or ``laser_mm=..,load_cell_N=..,marker_mm=..``.
``--map MAP.toml`` (human) writes FILE in a lab's format instead (.c3d, .mat, .csv, as the map
reads it, with ``<stem>.map.toml`` beside it), our schema to ``<stem>.schema.csv``.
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
    parser.add_argument("--force", action="store_true",
                        help="overwrite FILE and its truth file where they exist")
    parser.add_argument("--subject", default="P1", help="human: the Table-1 subject (P1 or P2)")
    parser.add_argument("--trials", type=int, default=None,
                        help="elephant: number of reaching trials (default 8)")
    parser.add_argument("--force-levels", default=None, metavar="N,N,...",
                        help="human: peak push of each trial, N (default 60,80,100,120,140)")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="human: record length, s (default 2; the push is released halfway "
                             "through records shorter than 2.2 s)")
    parser.add_argument("--sample-rate-hz", type=float, default=None, help="human: default 2000")
    parser.add_argument("--reach-s", default=None, metavar="LO,HI",
                        help="elephant: range of the reach durations, s (default 1,3)")
    add_effects_option(parser)
    parser.add_argument("--map", default=None, dest="map_path", metavar="MAP.toml",
                        help="human: also write the data as this lab map reads them, to --out "
                             "(.c3d, .mat or .csv); our schema goes to <stem>.schema.csv")
    parser.set_defaults(func=_run)


def _run(args) -> int:
    from pathlib import Path

    load_effects_option(args)
    from trunklab.datagen.errors import InputError
    from trunklab.datagen.measurements.synthesize import synthesize, truth_path

    from trunklab.datagen.atomic_output import check_output_file
    from trunklab.datagen.measurements.noise import parse_noise

    if args.seed < 0:
        raise InputError(f"--seed: expected an integer >= 0, got {args.seed}")
    parse_noise(args.noise)  # a bad --noise costs nothing
    lab_out = None
    if args.map_path:
        from trunklab.datagen.measurements.lab.mapping import load_mapping

        lab_map, lab_out = load_mapping(args.map_path), Path(args.out)
        if lab_map.model != args.model or lab_out.suffix.lower() not in (".c3d", ".mat", ".csv"):
            raise InputError(f"--map: a {args.model} map and --out FILE.c3d, .mat or .csv "
                             "(only human maps can be written)")
        check_output_file(lab_out, "--out", overwrite=args.force)
        args.out = str(lab_out.with_name(f"{lab_out.stem}.schema.csv"))
    if Path(args.out).suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise InputError(f"--out {Path(args.out).name}: expected a .csv or .parquet file name")
    check_output_file(args.out, "--out", overwrite=args.force)
    check_output_file(truth_path(args.out), "--out (its truth file)", overwrite=args.force)
    options = {}
    if args.model == "human":
        from trunklab.datagen.human import SUBJECTS

        if args.subject not in SUBJECTS:
            raise InputError(f"--subject {args.subject!r}: known subjects {', '.join(SUBJECTS)}")
        if args.trials is not None:
            raise InputError("--trials is for synth elephant; a human record has one trial per --force-levels")
        options["subject"] = args.subject
        options["protocol"] = _human_protocol(args)
    else:
        args.trials = 8 if args.trials is None else args.trials
        if not 2 <= args.trials <= 200:
            raise InputError(f"--trials must be between 2 (one is held out) and 200, got {args.trials}")
        options["n_trials"] = args.trials
        if args.reach_s is not None:
            lo, hi = _numbers("--reach-s", args.reach_s, count=2)
            if not 0.2 <= lo <= hi <= 30.0:
                raise InputError(f"--reach-s {args.reach_s}: expected 0.2 <= LO <= HI <= 30 seconds")
            options["duration_range_s"] = (lo, hi)
    out = synthesize(args.model, args.hidden, args.noise, args.seed, args.out, **options)
    print(f"wrote {out} (truth: {truth_path(out).name})")
    if lab_out is not None:
        import pandas as pd

        from trunklab.datagen.measurements.lab.export import export_human

        written, map_file = export_human(pd.read_csv(out), lab_map, lab_out)
        print(f"wrote {written} in the lab's format (read it with --map {map_file})")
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
