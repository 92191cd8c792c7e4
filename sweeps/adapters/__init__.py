"""Model adapters, looked up by the definition's ``model`` key."""

from __future__ import annotations

import importlib

from sweeps.adapters.base import Adapter, ParameterSpec, SimulationUnstable, failed_row, ok_row

_ADAPTERS = {"human": "sweeps.adapters.human:HumanAdapter",
             "elephant": "sweeps.adapters.elephant:ElephantAdapter"}
MODELS = tuple(_ADAPTERS)


def get_adapter(model: str) -> Adapter:
    module_name, _, class_name = _ADAPTERS[model].partition(":")
    return getattr(importlib.import_module(module_name), class_name)()


__all__ = ["MODELS", "Adapter", "ParameterSpec", "SimulationUnstable", "failed_row",
           "get_adapter", "ok_row"]
