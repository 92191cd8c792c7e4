"""``trunklab diagnose human|elephant --measurements FILE --out DIR [--add EFFECT] [--effects MODULE_OR_FILE]``.

Calibrates the baseline, localises the misfit, ranks every candidate effect, decides on
held-out data and writes DIR/report.json, DIR/report.md, PNG plots and DIR/diagnosis.rrd.
``--add EFFECT`` refits with that effect whatever the decision; ``--baseline CAL`` (elephant)
diagnoses relative to a ``trunklab calibrate elephant`` calibration. ``--map MAP.toml`` reads a
lab's C3D, TRC, MAT or CSV file instead: it is converted to DIR/<stem>.converted.csv (marker
fits to DIR/lab_markers.rrd) and diagnosed from there (docs/measurements.md).
"""

from __future__ import annotations

from trunklab.datagen.commands import (
    add_effects_option,
    add_map_option,
    load_effects_option,
    load_measurements_option,
)
from trunklab.datagen.families import family_names


def register(subparsers) -> None:
    parser = subparsers.add_parser("diagnose", help="find the effect a model is missing")
    parser.add_argument("model", choices=family_names())
    parser.add_argument("--measurements", required=True,
                        help="CSV or Parquet file (a lab's C3D, TRC, MAT or CSV with --map)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--add", default=None, help="refit with this effect regardless")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--baseline", default=None, metavar="CAL",
                        help="elephant: diagnose relative to this calibration "
                             "(trunklab calibrate elephant --json CAL)")
    add_effects_option(parser)
    add_map_option(parser)
    parser.set_defaults(func=_run)


def _run(args) -> int:
    load_effects_option(args)
    import sys

    from trunklab.datagen.atomic_output import check_output_dir
    from trunklab.datagen.diagnosis.report import format_figure as _fmt
    from trunklab.datagen.diagnosis.run import diagnose

    check_output_dir(args.out)  # before any conversion or fit
    if args.baseline is not None:
        from trunklab.datagen.io.preflight import check_text_file

        check_text_file(args.baseline, "--baseline")  # its loader would fail on bytes with a traceback
    measurements = load_measurements_option(args, args.measurements, args.out, model=args.model)
    report = diagnose(args.model, measurements, args.out, add=args.add,
                      progress=not args.no_progress, baseline=args.baseline)
    for warning in report.get("warnings", []):
        print(f"warning: {warning}", file=sys.stderr)
    b, w = report["baseline"], report["with_effect"]
    line = (f"baseline error {_fmt(b['error'])}, held-out {_fmt(b['heldout_error'])}; "
            f"missing effect: {report['missing_effect'] or 'none'}")
    if w is not None:
        line += (f"; with {w['effect']} = {_fmt(w['strength'])}: error {_fmt(w['error'])}, "
                 f"held-out {_fmt(w['heldout_error'])}")
    if report.get("decision_note"):
        line += f" ({report['decision_note']})"
    lead = report["ranking"][0] if report["ranking"] else {}
    if report["missing_effect"] is None and lead.get("detectable_strength") is not None:
        # Why say it: "none" from data too short to show a weak effect is not "none" from data
        # that would have shown it.
        line += (f" (leading {lead['effect']} = {_fmt(lead.get('strength'))}; these data could "
                 f"detect about {_fmt(lead['detectable_strength'], '.3g')})")
    print(line)
    if report.get("baseline_reference"):
        print(report["baseline_reference"]["note"])
    print(f"report: {args.out}/report.md")
    return 0

