"""``synthesize(model, hidden, noise, seed, out) -> Path``: write synthetic measurements.

The measurement file (CSV or Parquet by its extension) holds only what an instrument would
give; the truth goes beside it as ``<stem>.truth.json`` (``m.csv`` -> ``m.truth.json``),
never into the measurement file, so a diagnosis can be checked against it blind.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

from trunklab.datagen.effects import parse_effect_spec
from trunklab.datagen.errors import InputError
from trunklab.datagen.families import family
from trunklab.datagen.measurements.noise import NoiseModel, parse_noise


def truth_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.stem + ".truth.json")


def synthesize(model: str, hidden, noise: str | NoiseModel | None,
               seed: int, out: str | Path, **options) -> Path:
    out = Path(out)
    if out.suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise InputError(f"--out {out.name}: expected a .csv or .parquet file name")
    model_family = family(model)
    # One spec, an effect, or several (each NAME=S or an effect): several are planted together.
    specs = hidden if isinstance(hidden, (list, tuple)) else [hidden]
    effects = [parse_effect_spec(h, model=model) if isinstance(h, str) else h for h in specs]
    effects = tuple(e for e in effects if e is not None)
    if len({e.name for e in effects}) < len(effects):
        raise InputError("--hidden: each effect once")
    effect = effects[0] if len(effects) == 1 else (effects or None)
    noise_model = noise if isinstance(noise, NoiseModel) else parse_noise(noise)
    frame, truth = model_family.resolve("synthesise")(effect, noise_model, seed, **options)
    _write_frame(frame, out)
    truth_file = truth_path(out)
    truth_file.write_text(json.dumps(truth, indent=2))
    return out


def _write_frame(frame: pd.DataFrame, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    if out.suffix.lower() == ".csv":
        frame.to_csv(tmp, index=False)
    else:
        frame.to_parquet(tmp, index=False)
    os.replace(tmp, out)
