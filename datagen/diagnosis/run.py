"""``diagnose(model, measurements_path, out_dir, add=None, progress=True) -> dict``.

Loads and validates the measurements with the model family's loader (nothing else: a truth
file beside them is never opened), runs the family's diagnosis (:mod:`trunklab.datagen.families`)
and writes DIR/report.json, report.md, PNGs and a .rrd. Returns the report as written to
report.json.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from trunklab.datagen.effects import make_effect
from trunklab.datagen.families import family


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
    measured_trials(backbone)  # the diagnosis's own checks (rate, trial count) before any work
    return backbone, list(backbone.warnings)


def build_adapter(model: str, measurements_path: str | Path):
    """(the data the family's diagnosis takes, loader warnings) for a measurement file."""
    return family(model).resolve("load_measurements")(measurements_path)


def diagnose(model: str, measurements_path: str | Path, out_dir: str | Path,
             add: str | None = None, progress: bool = True, recording: bool = True) -> dict:
    from trunklab.datagen.diagnosis.report import write_report
    from trunklab.datagen.diagnosis.table_loop import write_table_report

    model_family = family(model)
    if add is not None:
        make_effect(add, 0.0, model=model)  # an unknown name is an InputError before any work
    data, warnings = build_adapter(model, measurements_path)
    result = model_family.resolve("diagnose")(data, add=add, progress=progress)
    result["warnings"] = warnings
    result["measurements"] = Path(measurements_path).name
    writer = write_table_report if result.get("measurement_kind") == "summary_table" else write_report
    return writer(result, out_dir, recording=recording)
