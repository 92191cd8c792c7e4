"""From a lab file and its map to our measurement schema, checked by our own loaders.

Contract: :func:`convert_lab_file(path, map_path)` returns a :class:`Converted`: the model
name, the frame in our schema (human time series or elephant backbone), what was understood
(``notes``), what looks wrong (``warnings``, the lab-side ones and the loader's), and for
marker data the ring fits. The frame has already passed the loader the diagnosis uses
(:func:`~trunklab.datagen.measurements.human_series.human_series_from_frame` or
:func:`~trunklab.datagen.measurements.elephant_backbone.elephant_backbone_from_frame`), so a
unit that cannot be right fails here with the loader's one line. :func:`write_converted`
writes the frame as CSV or Parquet, atomically (a killed run leaves no half file).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.mapping import LabMap, load_mapping


@dataclass(frozen=True, eq=False)
class Converted:
    model: str
    frame: pd.DataFrame
    notes: tuple[str, ...]
    warnings: tuple[str, ...]
    fits: tuple = field(default=())
    loaded: object = None


def convert_lab_file(path: str | Path, map_path: str | Path | LabMap) -> Converted:
    lab_map = map_path if isinstance(map_path, LabMap) else load_mapping(map_path)
    fits: tuple = ()
    if lab_map.model == "human":
        from trunklab.datagen.measurements.human_series import human_series_from_frame
        from trunklab.datagen.measurements.lab.human import human_frame

        frame, notes, warnings = human_frame(path, lab_map)
        loaded = human_series_from_frame(frame)
    else:
        from trunklab.datagen.measurements.elephant_backbone import elephant_backbone_from_frame
        from trunklab.datagen.measurements.lab.elephant import elephant_frame

        frame, notes, warnings, fit_list = elephant_frame(path, lab_map)
        loaded = elephant_backbone_from_frame(frame)
        fits = tuple(fit_list)
    warnings = list(warnings) + list(getattr(loaded, "warnings", ()))
    return Converted(lab_map.model, frame, tuple(notes), tuple(warnings), fits, loaded)


def write_converted(converted: Converted, out: str | Path) -> Path:
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".csv", ".parquet", ".pq"):
        raise InputError(f"--out {out.name}: expected a .csv or .parquet file")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.tmp")
        if suffix == ".csv":
            # 17 significant digits: the file reads back to the same doubles.
            converted.frame.to_csv(tmp, index=False, float_format="%.17g")
        else:
            converted.frame.to_parquet(tmp, index=False)
        tmp.replace(out)
    except OSError as exc:
        raise InputError(f"cannot write {out}: {exc.strerror or exc}") from None
    return out


def converted_path(out_dir: str | Path, measurements: str | Path) -> Path:
    """Where ``diagnose --map`` keeps the converted file: beside its report."""
    return Path(out_dir) / f"{Path(measurements).stem}.converted.csv"
