"""Shared fixtures: the repository root, and an effect registry a test leaves as it found it."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture
def isolated_effect_registry():
    """The process's effect registry and loaded plug-ins restored after the test: a plug-in
    loaded by one test must not become a diagnosis candidate in another."""
    from trunklab.datagen.effects import base, plugins

    base.effect_names()  # the built-in families registered first: a snapshot of an empty
    # registry would unregister them for every later test of this process
    registry, loaded, modules = dict(base._REGISTRY), dict(plugins._LOADED), set(sys.modules)
    yield
    base._REGISTRY.clear()
    base._REGISTRY.update(registry)
    plugins._LOADED.clear()
    plugins._LOADED.update(loaded)
    for name in set(sys.modules) - modules:
        if name.startswith("trunklab_plugin_") or name == "lab_effects":
            del sys.modules[name]
