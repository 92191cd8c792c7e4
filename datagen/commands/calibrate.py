"""``trunklab calibrate human --table FILE --json OUT``: fit the trunk model to a Table-2 file.

``trunklab calibrate elephant --measurements REF --json CAL``: fit the elephant baseline's
modulus profile and drag to reference backbones (the file ``diagnose elephant --baseline``
reads; :mod:`trunklab.datagen.diagnosis.elephant_calibration`). With ``--map MAP.toml`` the
reference is a lab's marker file (C3D, TRC, MAT, CSV), converted beside CAL first
(docs/measurements.md).
"""

from __future__ import annotations

import json
import math
import sys


def register(subparsers) -> None:
    calibrate = subparsers.add_parser("calibrate", help="calibrate a model to measured parameters")
    models = calibrate.add_subparsers(dest="model", metavar="MODEL", required=True)
    human = models.add_parser("human", help="human trunk: per load case and per subject")
    human.add_argument("--table", required=True, help="CSV or Parquet with the Table-2 columns")
    human.add_argument("--json", required=True, dest="json_out", help="where to write the report")
    human.add_argument("--rise-time-s", type=float, default=None,
                       help="rise time of the simulated step (default 0.010 s)")
    human.set_defaults(func=_human)
    elephant = models.add_parser("elephant", help="elephant trunk: modulus profile and drag from reference backbones")
    elephant.add_argument("--measurements", required=True, help="reference backbones (CSV or Parquet)")
    elephant.add_argument("--json", required=True, dest="json_out", help="where to write the calibration")
    elephant.add_argument("--no-progress", action="store_true")
    from trunklab.datagen.commands import add_map_option

    add_map_option(elephant)
    elephant.set_defaults(func=_elephant)


def _elephant(args) -> int:
    from pathlib import Path

    from trunklab.datagen.diagnosis.elephant_calibration import calibrate_elephant
    from trunklab.datagen.diagnosis.run import load_elephant_measurements

    from trunklab.datagen.atomic_output import check_output_file
    from trunklab.datagen.commands import load_measurements_option

    check_output_file(args.json_out, "--json")  # before any conversion or fit
    measurements = load_measurements_option(args, args.measurements, Path(args.json_out).parent,
                                            model="elephant", log_rings=False)
    backbone, warnings = load_elephant_measurements(measurements)
    for warning in warnings:
        print(f"warning: {warning}")
    report = calibrate_elephant(backbone, source=Path(args.measurements).name, progress=not args.no_progress)
    out = Path(args.json_out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(report, indent=2))
    tmp.replace(out)
    for warning in report["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    p, fit, held = report["parameters"], report["fit"], report["heldout"]
    print(f"E base {p['youngs_modulus_base_Pa']:.4g} Pa, middle {p['youngs_modulus_middle_Pa']:.4g}, "
          f"tip {p['youngs_modulus_tip_Pa']:.4g}; drag {p['drag_per_s']:.3g} /s; chi^2/dof "
          f"fitting {fit['paper']['chi2_per_dof']:.3g} -> {fit['calibrated']['chi2_per_dof']:.3g}, "
          f"held out {held['paper']['chi2_per_dof']:.3g} -> {held['calibrated']['chi2_per_dof']:.3g}")
    return 0


def _human(args) -> int:
    from trunklab.datagen.errors import InputError
    from trunklab.datagen.human.calibration import calibrate_table
    from trunklab.datagen.human.excitation import DEFAULT_RISE_TIME_S

    from trunklab.datagen.atomic_output import check_output_file, write_text_atomic
    from trunklab.datagen.diagnosis.report import format_figure
    from trunklab.datagen.human.table import check_row, load_table
    from trunklab.datagen.measurements.human_table import human_table_from_frame

    rise = DEFAULT_RISE_TIME_S if args.rise_time_s is None else args.rise_time_s
    if not (math.isfinite(rise) and 0.0 <= rise < 1.0):
        raise InputError(f"--rise-time-s: {rise!r} must lie in [0, 1) s")
    out = check_output_file(args.json_out, "--json")
    # Units, duplicated rows: a table in wrong units fails here, before any fit or file.
    table = load_table(args.table)
    human_table_from_frame(table)
    if all(check_row(row) for row in table.to_dict("records")):
        raise InputError(f"--table {args.table}: no row is consistent enough to calibrate to "
                         "(K = F_max/d0 or f_d = f_n sqrt(1 - zeta^2) fails in every row)")
    report = calibrate_table(args.table, rise_time_s=rise, progress=True)
    write_text_atomic(out, json.dumps(report, indent=2))
    for section in ("per_load_case", "per_subject"):
        s = report[section]
        print(f"{section}: max rel error d0 {format_figure(s['max_rel_error_d0'], '.4f')}, "
              f"wn {format_figure(s['max_rel_error_wn'], '.4f')} over {s['n_rows_scored']} consistent rows")
    return 0
