"""``diagnose(model, measurements_path, out_dir, add=None, progress=True) -> dict``.

Loads and validates the measurements (nothing else: a truth file beside them is never
opened), builds the model's diagnosis adapter, runs the loop of
:mod:`datagen.diagnosis.loop` (human) or :mod:`datagen.diagnosis.elephant_loop` (elephant)
and writes DIR/report.json, report.md, PNGs and a .rrd.
Returns the report as written to report.json.
"""

from __future__ import annotations

from pathlib import Path

from datagen.effects import make_effect
from datagen.errors import InputError


def build_adapter(model: str, measurements_path: str | Path):
    """(adapter, loader warnings) for a measurement file of ``model``: for the human model
    a :class:`~datagen.diagnosis.adapter.DiagnosisModel`, for the elephant the validated
    backbone that :func:`~datagen.diagnosis.elephant_loop.run_elephant_loop` takes."""
    if model == "human":
        from datagen.diagnosis.human_model import HumanDiagnosisModel
        from datagen.measurements.human_series import load_human_series

        series = load_human_series(measurements_path)
        return HumanDiagnosisModel(series), list(series.warnings)
    if model == "elephant":
        from datagen.diagnosis.elephant_loop import measured_trials
        from datagen.measurements.elephant_backbone import load_elephant_backbone

        backbone = load_elephant_backbone(measurements_path)
        measured_trials(backbone)  # the diagnosis's own checks (rate, trial count) before any work
        return backbone, list(backbone.warnings)
    raise InputError(f"model {model!r}: expected human or elephant")


def diagnose(model: str, measurements_path: str | Path, out_dir: str | Path,
             add: str | None = None, progress: bool = True, recording: bool = True) -> dict:
    from datagen.diagnosis.loop import run_loop
    from datagen.diagnosis.report import write_report

    if add is not None:
        make_effect(add, 0.0, model=model)  # an unknown name is an InputError before any work
    adapter, warnings = build_adapter(model, measurements_path)
    if model == "elephant":
        from datagen.diagnosis.elephant_loop import run_elephant_loop

        result = run_elephant_loop(adapter, add=add, progress=progress)
    else:
        result = run_loop(adapter, add=add, progress=progress)
    result["warnings"] = warnings
    result["measurements"] = Path(measurements_path).name
    return write_report(result, out_dir, recording=recording)
