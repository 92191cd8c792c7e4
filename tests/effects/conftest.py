"""Each test here leaves the process's effect registry and loaded plug-ins as it found them:
a plug-in loaded by one test must not become a diagnosis candidate in another."""

import pytest


@pytest.fixture(autouse=True)
def _registry_restored(isolated_effect_registry):
    yield
