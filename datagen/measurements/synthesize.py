"""``synthesize(model, hidden, noise, seed, out) -> Path``: write synthetic measurements.

The measurement file (CSV or Parquet by its extension) holds only what an instrument would
give; the truth goes beside it as ``<stem>.truth.json`` (``m.csv`` -> ``m.truth.json``),
never into the measurement file, so a diagnosis can be checked against it blind. The two
files are renamed into place together only when both are written: a failed run leaves the
previous pair as it was.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from trunklab.datagen.atomic_output import atomic_file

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
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise InputError(f"--seed: expected an integer in [0, 2^63), got {seed!r}")
    frame, truth = model_family.resolve("synthesise")(effect, noise_model, seed, **options)
    numbers = frame.select_dtypes("number").to_numpy(float)
    if not np.isfinite(numbers).all():
        raise InputError("synth: the simulated measurements are not finite (an effect too strong "
                         "for the trunk?); nothing was written")
    # Both files or neither: each is written beside its target and renamed into place only
    # once both are whole (datagen/atomic_output.py).
    with atomic_file(out) as tmp_frame, atomic_file(truth_path(out)) as tmp_truth:
        _write_frame(frame, tmp_frame, out.suffix.lower())
        tmp_truth.write_text(json.dumps(truth, indent=2))
    return out


def _write_frame(frame: pd.DataFrame, tmp: Path, suffix: str) -> None:
    if suffix == ".csv":
        frame.to_csv(tmp, index=False)
    else:
        frame.to_parquet(tmp, index=False)
