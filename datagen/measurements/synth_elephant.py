"""Synthetic elephant backbone measurements with a hidden effect and marker noise.

Reaching trials come from the elephant model's own generator
(:func:`trunklab.datagen.elephant.synthetic.generate_reaching_trials`: smooth force programmes of B
and BE reaches through the rod model, one in three a pure bend), run on a trunk carrying
the hidden effect. The recorded section centres get i.i.d. Gaussian marker noise of
``noise.marker_sd_m`` per coordinate (3 mm by default, see :mod:`noise`). The truth
(effect, strength, noise, seed, intended classes, durations) is returned apart.
"""

from __future__ import annotations

import pandas as pd

from trunklab.datagen.effects import Effect
from trunklab.datagen.measurements.hidden import as_effects, truth_fields
from trunklab.datagen.measurements.noise import NoiseModel
from trunklab.datagen.measurements.schemas import ELEPHANT_BACKBONE


def synthesize_elephant(hidden: "Effect | tuple[Effect, ...] | None", noise: NoiseModel, seed: int, n_trials: int = 8,
                        progress: bool = False, duration_range_s=(1.0, 3.0)) -> tuple[pd.DataFrame, dict]:
    """(backbone frame, truth); reach durations are drawn uniformly in ``duration_range_s``."""
    from trunklab.datagen.elephant.synthetic import generate_reaching_trials

    effects = as_effects(hidden)
    frame, truth = generate_reaching_trials(
        n_trials, seed, noise_m=noise.marker_sd_m, effects=effects,
        progress=progress, duration_range_s=duration_range_s)
    frame = frame[list(ELEPHANT_BACKBONE.columns)].copy()
    frame["trial"] = frame["trial"].map(lambda k: f"T{int(k) + 1:02d}")
    return frame, {
        "model": "elephant", "seed": seed, "n_trials": n_trials,
        **truth_fields(effects),
        "noise": noise.as_dict(),
        "intended_class": list(truth.intended_class),
        "duration_s": [float(d) for d in truth.duration_s],
    }
