"""``diagnose(model, measurements_path, out_dir, add=None, progress=True) -> dict``.

Loads and validates the measurements with the model family's loader (nothing else: a truth
file beside them is never opened), runs the family's diagnosis (:mod:`trunklab.datagen.families`)
and writes DIR/report.json, report.md, PNGs and a .rrd, all staged and moved into DIR
together only once every one is written (a failure leaves DIR as it was). The output folder
is checked, and the measurements' size and plausibility, before any fitting. A baseline
parameter left at a bound of its range is a warning in the report. Returns the report as
written to report.json.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from trunklab.datagen.atomic_output import check_output_dir, staged_dir
from trunklab.datagen.effects import make_effect
from trunklab.datagen.errors import InputError
from trunklab.datagen.families import family
from trunklab.datagen.diagnosis.metrics import bound_side
from trunklab.datagen.measurements.plausibility import check_resolves_trunk


# What a diagnosis gets through within its time target (docs/diagnosis.md, "Speed"): the
# human bench, 20 005 samples, takes about 20 s of a 60 s target; the elephant one, 1 714
# frames of 8 reaches, 50-110 s of 120 s. Larger files are refused before any work.
MAX_HUMAN_SAMPLES = 60_000
MAX_ELEPHANT_FRAMES = 4_000
# Owned outputs of a diagnosis: an earlier run's copy is removed when this run did not write
# it again (error_steps.png of a stepwise run, say), so a folder never mixes two runs.
DIAGNOSIS_OUTPUTS = ("report.json", "report.md", "signals.png", "residual_map.png", "error_steps.png",
                     "diagnosis.rrd", "discovered_effect.py", "table_fit.png")


def check_fits_time_target(size: int, limit: int, what: str, path: str | Path) -> None:
    if size > limit:
        megabytes = Path(path).stat().st_size / 1e6
        raise InputError(f"--measurements {Path(path).name}: {size} {what} ({megabytes:.1f} MB); a diagnosis "
                         f"takes at most {limit} within its time target: decimate, or split the trials "
                         "over several files")


def bound_warnings(data, baseline: dict) -> list[str]:
    """A warning for each baseline parameter the fit left at a bound of its range: the data
    asked for more than the model allows, so its errors and intervals are not to be trusted."""
    names = getattr(data, "base_names", None)
    if not names or not baseline.get("parameters"):
        return []
    out = []
    for name, lo, hi in zip(names, data.base_lower, data.base_upper):
        value = baseline["parameters"].get(name)
        if value is None or not (math.isfinite(lo) and math.isfinite(hi)):
            continue
        side = bound_side(value, lo, hi)
        if side:
            out.append(f"baseline fit: {name} = {value:.4g} sits at the {side} bound of its range "
                       f"[{lo:g}, {hi:g}]; the measurements may be in wrong units or not a trunk")
    return out


@dataclass(frozen=True)
class SummaryTableFile:
    """A human summary table (seed 000's Table 2 columns), checked, to be diagnosed by
    :mod:`trunklab.datagen.diagnosis.table_loop`."""

    path: Path


def load_human_measurements(measurements_path: str | Path):
    """(the data the human diagnosis takes, loader warnings): a
    :class:`~trunklab.datagen.diagnosis.adapter.DiagnosisModel` of a time series, or a
    :class:`SummaryTableFile` for a file with the summary table's columns."""
    from trunklab.datagen.diagnosis.table_loop import is_summary_table

    if is_summary_table(measurements_path):
        from trunklab.datagen.measurements.human_table import load_human_table

        frame, checks = load_human_table(measurements_path)  # its checks, before any work
        warnings = [f"{frame.loc[i, 'subject']} at {c.force_max_N:g} N is not fitted: {'; '.join(c.failures)}"
                    for i, c in enumerate(checks) if not c.usable]
        return SummaryTableFile(Path(measurements_path)), warnings
    from trunklab.datagen.diagnosis.human_model import HumanDiagnosisModel
    from trunklab.datagen.measurements.human_series import load_human_series

    series = load_human_series(measurements_path)
    check_fits_time_target(sum(t.n_samples for t in series.trials), MAX_HUMAN_SAMPLES, "samples",
                           measurements_path)
    for trial in series.trials:  # sampled fast and long enough to show the trunk ringing
        check_resolves_trunk(trial.t_s, "human time series", f"{trial.subject}/{trial.trial}")
    return HumanDiagnosisModel(series), list(series.warnings)


def diagnose_human(data, add: str | None = None, progress: bool = True) -> dict:
    """The human diagnosis of a time series (:func:`~trunklab.datagen.diagnosis.loop.run_loop`)
    or of a summary table (:func:`~trunklab.datagen.diagnosis.table_loop.run_table`)."""
    if isinstance(data, SummaryTableFile):
        from trunklab.datagen.diagnosis.table_loop import run_table

        return run_table(data.path, add=add, progress=progress)
    from trunklab.datagen.diagnosis.loop import run_loop

    return run_loop(data, add=add, progress=progress)


def load_elephant_measurements(measurements_path: str | Path):
    """(the validated backbone :func:`~trunklab.datagen.diagnosis.elephant_loop.run_elephant_loop`
    takes, loader warnings)."""
    from trunklab.datagen.diagnosis.elephant_loop import measured_trials
    from trunklab.datagen.measurements.elephant_backbone import load_elephant_backbone

    backbone = load_elephant_backbone(measurements_path)
    check_fits_time_target(sum(t.t_s.size for t in backbone.trials), MAX_ELEPHANT_FRAMES,
                           "backbone frames", measurements_path)
    measured_trials(backbone)  # the diagnosis's own checks (rate, trial count) before any work
    return backbone, list(backbone.warnings)


def build_adapter(model: str, measurements_path: str | Path):
    """(the data the family's diagnosis takes, loader warnings) for a measurement file."""
    return family(model).resolve("load_measurements")(measurements_path)


def diagnose(model: str, measurements_path: str | Path, out_dir: str | Path,
             add: str | None = None, progress: bool = True, recording: bool = True,
             baseline: str | Path | None = None) -> dict:
    from trunklab.datagen.diagnosis.report import write_report
    from trunklab.datagen.diagnosis.table_loop import write_table_report

    model_family = family(model)
    check_output_dir(out_dir)  # before the minute of fitting, not after it
    if add is not None:
        make_effect(add, 0.0, model=model)  # an unknown name is an InputError before any work
    options = {}
    if baseline is not None:  # a calibration of the elephant baseline, read before any work
        from trunklab.datagen.diagnosis.elephant_baseline import load_baseline
        from trunklab.datagen.errors import InputError

        if model != "elephant":
            raise InputError("--baseline is for the elephant model (trunklab calibrate elephant)")
        options["baseline"] = load_baseline(baseline)
    data, warnings = build_adapter(model, measurements_path)
    result = model_family.resolve("diagnose")(data, add=add, progress=progress, **options)
    result["warnings"] = (list(warnings) + list(result.get("warnings", []))  # the family's own, after the loader's
                          + bound_warnings(data, result.get("baseline") or {}))
    result["measurements"] = Path(measurements_path).name
    writer = write_table_report if result.get("measurement_kind") == "summary_table" else write_report
    # All files of the report appear together or not at all: a writer that fails leaves the
    # previous report as it was (datagen/atomic_output.py).
    with staged_dir(out_dir, owned=DIAGNOSIS_OUTPUTS) as stage:
        return writer(result, stage, recording=recording)
