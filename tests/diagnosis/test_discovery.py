"""Discovery of missing T8 force terms, on foreign truth data only (tests/foreign/human_truth.py).

Each case: a foreign trunk's measurement file, the linear stage's baseline (its fitted
approximation where it replaces the FE), then :func:`discover`. The planted strengths in
physical units: strain stiffening s k / u_ref^2 = 0.25 * 6847.8 / 0.02^2 = 4.28e6 N/m^3;
quadratic damping 800 N s^2/m^2.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from trunklab.datagen.diagnosis.discovery import _lowpass, discover, library, write_discovered_effect

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "foreign"))
import human_truth as ht  # noqa: E402

SHORT = ht.Protocol(force_levels_N=(60.0, 80.0, 100.0, 120.0, 140.0), duration_s=1.2, sample_rate_hz=500.0)


@pytest.fixture(scope="module")
def discovered(tmp_path_factory):
    """discover() on the linear stage's baseline of a foreign case, once per case."""
    from trunklab.datagen.diagnosis.linear_stage import linear_stage
    from trunklab.datagen.diagnosis.run import load_human_measurements

    cache = {}

    def get(effect, strength):
        if (effect, strength) not in cache:
            path, _ = ht.write_case(tmp_path_factory.mktemp("case") / "m.csv", "sdof", effect, strength,
                                    protocol=SHORT)
            adapter, _ = load_human_measurements(path)
            fe, approx, _ = linear_stage(adapter)
            model = approx or fe
            cache[effect, strength] = (discover(model, model.base_x0), model)
        return cache[effect, strength]

    return get


@pytest.fixture
def isolated_effect_registry():
    """A plug-in loaded here must not become a diagnosis candidate in another test."""
    from trunklab.datagen.effects import base, plugins

    registry, loaded, modules = dict(base._REGISTRY), dict(plugins._LOADED), set(sys.modules)
    yield
    base._REGISTRY.clear()
    base._REGISTRY.update(registry)
    plugins._LOADED.clear()
    plugins._LOADED.update(loaded)
    for name in set(sys.modules) - modules:
        if name.startswith("trunklab_plugin_"):
            del sys.modules[name]


def test_relaxation_memory_is_the_maxwell_springs_extension():
    # A displacement ramp u = t: the Maxwell spring stretches by tau (1 - exp(-t / tau)).
    dt, tau = 2e-3, 0.2
    t = np.arange(0, 1.0, dt)
    term = next(x for x in library(dt) if x.name == "relax_v(0.2 s)")
    exact = tau * (1 - np.exp(-t / tau))
    assert np.max(np.abs(term.phi(t, np.ones_like(t), dt) - exact)) < 1e-5 * tau
    assert np.allclose(_lowpass(np.ones(5000), 0.05, dt)[-1], 1.0)


def test_strain_stiffening_is_found_as_a_cubic_stiffening(discovered):
    result, _ = discovered("strain_stiffening", 0.25)
    assert result is not None
    top = result["terms"][0]
    assert top["term"] == "u^3" and top["kind"] == "stiffening" and top["units"] == "N/m^3"
    assert top["ci95"][0] < top["coefficient"] < top["ci95"][1]
    assert result["heldout_excess_explained"] >= 0.5
    assert result["heldout_error"] < result["heldout_error_before"]


def test_quadratic_damping_is_found_with_its_coefficient(discovered):
    result, _ = discovered("quadratic_damping", 800.0)
    assert result is not None
    top = result["terms"][0]
    assert top["term"] == "v|v|" and top["kind"] == "quadratic_damping"
    assert abs(top["coefficient"] - 800.0) < 0.3 * 800.0
    assert result["heldout_excess_explained"] >= 0.5


def test_null_file_discovers_nothing(discovered):
    result, _ = discovered(None, 0.0)
    assert result is None


def test_discovered_effect_file_loads_and_is_the_discovered_force(discovered, tmp_path,
                                                                  isolated_effect_registry):
    import json

    from trunklab.datagen.effects.base import effect_class
    from trunklab.datagen.effects.plugins import load_plugins
    from trunklab.effects import HumanEffectContext
    from trunklab.effects.testing import check_effect

    result, _ = discovered("strain_stiffening", 0.25)
    result = json.loads(json.dumps(result))  # JSON-serialisable as promised
    path = write_discovered_effect(result, tmp_path / "discovered.py")
    assert result["effect_file"] == "discovered.py"
    load_plugins([str(path)])
    cls = effect_class("discovered_effect", model="human")
    u = np.array([-0.01, 0.0, 0.005, 0.02, 0.03])
    v = np.array([0.1, -0.2, 0.0, 0.05, -0.01])
    codes = {t.name: t for t in library(1e-3)}
    expected = sum(t["coefficient"] * codes[t["term"]].phi(u, v, 1e-3) for t in result["terms"]
                   if codes.get(t["term"]) is not None and codes[t["term"]].code is not None)
    force = cls(1.0).force(1.0, u, v, HumanEffectContext(7000.0))
    assert np.allclose(force, expected, rtol=1e-12, atol=1e-12)
    assert np.allclose(cls(0.0).force(0.0, u, v, HumanEffectContext(7000.0)), 0.0)
    assert check_effect(cls).passed


def test_memory_terms_are_listed_but_not_in_the_force(tmp_path, isolated_effect_registry):
    from trunklab.datagen.effects.base import effect_class
    from trunklab.datagen.effects.plugins import load_plugins
    from trunklab.effects import HumanEffectContext

    result = {"terms": [{"term": "relax_v(0.2 s)", "kind": "relaxation", "coefficient": 3400.0,
                         "units": "N/m", "ci95": [3000.0, 3800.0], "time_constant_s": 0.2}],
              "heldout_error": 0.01, "heldout_error_before": 0.05, "heldout_excess_explained": 0.9,
              "effect_file": None}
    path = write_discovered_effect(result, tmp_path / "memory_only.py")
    text = path.read_text()
    assert "Not expressible as a memoryless force" in text and "relax_v(0.2 s)" in text
    load_plugins([str(path)])
    cls = effect_class("discovered_effect", model="human")
    assert np.all(cls(1.0).force(1.0, np.array([0.01, 0.02]), np.array([0.1, 0.0]),
                                 HumanEffectContext(7000.0)) == 0.0)
