"""Each test here leaves the process's effect registry and loaded plug-ins as it found them:
a plug-in loaded by one test must not become a diagnosis candidate in another."""

import sys

import pytest

from trunklab.datagen.effects import base, plugins


@pytest.fixture(autouse=True)
def isolated_effect_registry():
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
