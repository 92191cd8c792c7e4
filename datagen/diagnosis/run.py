"""``diagnose(model, measurements_path, out_dir, add=None, progress=True) -> dict``.

Loads and validates the measurements with the model family's loader (nothing else: a truth
file beside them is never opened), runs the family's diagnosis (:mod:`trunklab.datagen.families`)
and writes DIR/report.json, report.md, PNGs and a .rrd. Returns the report as written to
report.json.
"""

from __future__ import annotations

from pathlib import Path

from trunklab.datagen.effects import make_effect
from trunklab.datagen.families import family


def load_human_measurements(measurements_path: str | Path):
    """(a :class:`~trunklab.datagen.diagnosis.adapter.DiagnosisModel` of the series, loader warnings)."""
    from trunklab.datagen.diagnosis.human_model import HumanDiagnosisModel
    from trunklab.datagen.measurements.human_series import load_human_series

    series = load_human_series(measurements_path)
    return HumanDiagnosisModel(series), list(series.warnings)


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

    model_family = family(model)
    if add is not None:
        make_effect(add, 0.0, model=model)  # an unknown name is an InputError before any work
    data, warnings = build_adapter(model, measurements_path)
    result = model_family.resolve("diagnose")(data, add=add, progress=progress)
    result["warnings"] = warnings
    result["measurements"] = Path(measurements_path).name
    return write_report(result, out_dir, recording=recording)
