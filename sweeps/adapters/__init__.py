"""Model adapters, looked up by the definition's ``model`` key in the model families
(:mod:`trunklab.datagen.families`)."""

from __future__ import annotations

from trunklab.datagen.families import family, family_names
from trunklab.sweeps.adapters.base import Adapter, ParameterSpec, SimulationUnstable, failed_row, ok_row

MODELS = family_names()


def get_adapter(model: str) -> Adapter:
    return family(model).resolve("sweep_adapter")()


__all__ = ["MODELS", "Adapter", "ParameterSpec", "SimulationUnstable", "failed_row",
           "get_adapter", "ok_row"]
