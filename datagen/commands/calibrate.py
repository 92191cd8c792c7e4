"""``trunklab calibrate human --table FILE --json OUT``: fit the trunk model to a Table-2 file."""

from __future__ import annotations

import json


def register(subparsers) -> None:
    calibrate = subparsers.add_parser("calibrate", help="calibrate a model to measured parameters")
    models = calibrate.add_subparsers(dest="model", metavar="MODEL", required=True)
    human = models.add_parser("human", help="human trunk: per load case and per subject")
    human.add_argument("--table", required=True, help="CSV or Parquet with the Table-2 columns")
    human.add_argument("--json", required=True, dest="json_out", help="where to write the report")
    human.add_argument("--rise-time-s", type=float, default=None,
                       help="rise time of the simulated step (default 0.010 s)")
    human.set_defaults(func=_human)


def _human(args) -> int:
    from pathlib import Path

    from trunklab.datagen.errors import InputError
    from trunklab.datagen.human.calibration import calibrate_table
    from trunklab.datagen.human.excitation import DEFAULT_RISE_TIME_S

    rise = DEFAULT_RISE_TIME_S if args.rise_time_s is None else args.rise_time_s
    if not 0.0 <= rise < 1.0:
        raise InputError(f"--rise-time-s: {rise!r} must lie in [0, 1) s")
    report = calibrate_table(args.table, rise_time_s=rise, progress=True)
    out = Path(args.json_out)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(report, indent=2))
    tmp.replace(out)
    for section in ("per_load_case", "per_subject"):
        s = report[section]
        print(f"{section}: max rel error d0 {s['max_rel_error_d0']:.4f}, wn {s['max_rel_error_wn']:.4f} "
              f"over {s['n_rows_scored']} consistent rows")
    return 0
