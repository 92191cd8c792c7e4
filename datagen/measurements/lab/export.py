"""Our human time series written the way a lab's map reads it: synthetic data in the lab's format.

Contract: :func:`export_human(frame, lab_map, out)` writes the trials of a human time-series
frame one after another into one lab file (``.c3d`` with ezc3d, ``.mat`` v5 with scipy.io, or
a ``.csv``), each channel under the map's label and in its raw unit (``raw = (SI / factor(unit)
- offset) / scale``, the inverse of what the map does; an ``offset = "baseline"`` is written
as 0), with ``QUIET_S`` of rest between trials. It returns ``(file, map_file)``: beside the
file, ``<stem>.map.toml`` is the map with the trials' windows filled in, so that
``trunklab measurements convert FILE --map <stem>.map.toml`` gives the frame back (to the
file format's precision: 32-bit floats in C3D). Only the human model is exported; marker
rings would need a cross-section model the kit does not have.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.lab.units import si_factor

QUIET_S = 0.5
_DEFAULT_UNIT = {"force": "N", "length": "mm"}


def export_human(frame: pd.DataFrame, lab_map, out: str | Path) -> tuple[Path, Path]:
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".c3d", ".mat", ".csv"):
        raise InputError(f"--out {out.name}: with --map, expected a .c3d, .mat or .csv file")
    if lab_map.model != "human":
        raise InputError("synth --map: only human maps can be written (the elephant needs marker rings)")
    t = frame["t_s"].to_numpy(float)
    rate = float(np.round(1.0 / np.median(np.diff(t[: min(len(t), 1000)])), 6))
    quiet = int(round(QUIET_S * rate))
    channels = {lab_map.force.channel: [], lab_map.displacement.channel: []}
    raw_units, trials, cursor = {}, [], quiet
    for cmap, column, quantity, to_unit in ((lab_map.force, "force_N", "force", 1.0),
                                            (lab_map.displacement, "displacement_mm", "length", 1e-3)):
        unit = cmap.unit or _DEFAULT_UNIT[quantity]
        factor = si_factor(quantity, unit, f"{cmap.role} channel {cmap.channel!r}")
        offset = cmap.offset if isinstance(cmap.offset, float) else 0.0
        raw_units[cmap.channel] = unit if cmap.scale == 1.0 else "V"
        rest = (0.0 - offset) / cmap.scale
        series = [np.full(quiet, rest)]
        for _, rows in frame.groupby(["subject", "trial"], sort=False):
            si = rows[column].to_numpy(float) * to_unit
            series += [(si / factor - offset) / cmap.scale, np.full(quiet, rest)]
        channels[cmap.channel] = np.concatenate(series)
    for (_, name), rows in frame.groupby(["subject", "trial"], sort=False):
        n = len(rows)
        trials.append({"name": str(name), "force_max_N": float(rows["force_max_N"].iloc[0]),
                       "start_s": cursor / rate, "end_s": (cursor + n - 1) / rate})
        cursor += n + quiet
    time_name = lab_map.file.time or "time_s"
    _write(out, suffix, channels, raw_units, rate, time_name)
    file_section = ({"time": time_name, "time_unit": "s"} if suffix != ".c3d" else {})
    map_path = out.with_name(f"{out.stem}.map.toml")
    first = frame.iloc[0]
    # The person is the synthetic one; the windows are where the trials were written.
    subject = {"name": str(first["subject"]), **{k: float(first[k]) for k in ("age_y", "mass_kg", "height_cm")}}
    map_path.write_text(_map_text(lab_map, file_section, trials, subject), encoding="utf-8")
    return out, map_path


def _write(out: Path, suffix: str, channels: dict, units: dict, rate: float, time_name: str) -> None:
    n = len(next(iter(channels.values())))
    time = np.arange(n) / rate
    tmp = out.with_name(f".{out.name}.tmp{suffix}")
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".c3d":
        import ezc3d

        c3d = ezc3d.c3d()
        c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
        c3d["parameters"]["POINT"]["LABELS"]["value"] = ()
        c3d["parameters"]["ANALOG"]["RATE"]["value"] = [rate]
        c3d["parameters"]["ANALOG"]["LABELS"]["value"] = tuple(channels)
        c3d["parameters"]["ANALOG"]["UNITS"]["value"] = [units[c] for c in channels]
        c3d["data"]["points"] = np.zeros((4, 0, n))
        c3d["data"]["analogs"] = np.stack(list(channels.values()))[None]
        c3d.write(str(tmp))
    elif suffix == ".mat":
        import scipy.io

        bad = [c for c in [*channels, time_name] if not c.isidentifier()]
        if bad:
            raise InputError(f"--map: {bad[0]!r} cannot be a MATLAB variable name")
        scipy.io.savemat(str(tmp), {time_name: time, **channels})
    else:
        pd.DataFrame({time_name: time, **channels}).to_csv(tmp, index=False, float_format="%.17g")
    tmp.replace(out)


def _map_text(lab_map, file_section: dict, trials: list[dict], subject: dict) -> str:
    def value(v):
        return json.dumps(v) if isinstance(v, str) else repr(float(v))

    lines = ['model = "human"', ""]
    for title, table in (("file", file_section),
                         ("subject", subject),
                         ("force", _channel(lab_map.force)),
                         ("displacement", _channel(lab_map.displacement)),
                         ("time_base", {"max_gap_s": lab_map.time_base.max_gap_s})):
        if table:
            lines += [f"[{title}]"] + [f"{k} = {value(v)}" for k, v in table.items()] + [""]
    for trial in trials:
        lines += ["[[trials]]"] + [f"{k} = {value(v)}" for k, v in trial.items()] + [""]
    return "\n".join(lines)


def _channel(cmap) -> dict:
    return {"channel": cmap.channel, "unit": cmap.unit or _DEFAULT_UNIT["force" if cmap.role == "force" else "length"],
            "scale": cmap.scale, "offset": cmap.offset}
