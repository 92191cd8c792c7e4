"""trunklab: trunk biomechanics in one namespace.

The few objects a notebook starts from, importable as ``from trunklab import ...``:

- the two models: :class:`HumanTrunk` (beam FE of the human trunk, with
  :func:`subject_anthropometry` and :func:`calibrated_parameters` for a subject) and
  :class:`ElephantTrunk` (the rod model of the elephant trunk);
- :func:`make_effect`: a named, nested physical effect (a registered name, an effect class or
  ``"package.module:Class"``);
- :func:`run_sweep`, :func:`open_dataset` and :func:`read_table`: a sweep definition into a
  Parquet database, that database opened again, and its rows as an Arrow table;
- :func:`train_surrogate`, :func:`load_surrogate` and :func:`evaluate_surrogate`: torch
  surrogates trained on a database;
- :func:`synthesize` and :func:`diagnose`: measurements with a hidden effect (the truth in a
  separate file), and measurements against a model: the missing effect and a report.

Each name is imported on first use, so ``import trunklab`` stays cheap and pulls in neither
torch, cvxpy nor rerun. The sub-packages are ``trunklab.datagen`` (physics, measurements,
diagnosis, CLI), ``trunklab.sweeps``, ``trunklab.surrogates`` and ``trunklab.effects``.
"""

from __future__ import annotations

import importlib
from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("trunklab")
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

# public name -> module that defines it
_EXPORTS = {
    "HumanTrunk": "trunklab.datagen.human.model",
    "subject_anthropometry": "trunklab.datagen.human.anthropometry",
    "calibrated_parameters": "trunklab.datagen.human",
    "ElephantTrunk": "trunklab.datagen.elephant.trunk",
    "Effect": "trunklab.datagen.effects.base",
    "make_effect": "trunklab.datagen.effects.base",
    "effect_names": "trunklab.datagen.effects.base",
    "run_sweep": "trunklab.sweeps",
    "open_dataset": "trunklab.datagen.io.dataset",
    "read_table": "trunklab.datagen.io.dataset",
    "synthesize": "trunklab.datagen.measurements.synthesize",
    "train_surrogate": "trunklab.surrogates",
    "evaluate_surrogate": "trunklab.surrogates",
    "load_surrogate": "trunklab.surrogates.checkpoint",
    "diagnose": "trunklab.datagen.diagnosis.run",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'trunklab' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
