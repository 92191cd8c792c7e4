"""Discovery of missing T8 force terms, on foreign truth data only (tests/foreign/human_truth.py).

Each case: a foreign one-mass trunk's measurement file, a linear baseline, then
:func:`discover`. The baseline is the linear stage's (its fitted approximation where it
replaces the FE) for the planted nonlinear effects; for the null file and the Maxwell
element it is a plain fitted one-mode approximation: the linear stage tries every order and
linear element there (minutes on a null file), and its relaxation element would take the
Maxwell element in itself. Planted strengths in physical units: strain stiffening
s k / u_ref^2 = 0.25 * 6847.8 / 0.02^2 = 4.28e6 N/m^3; quadratic damping 800 N s^2/m^2; the
Maxwell spring s k = 0.5 * 6847.8 = 3424 N/m, its time constant 0.2 s; the contact stop
3 k = 20543 N/m beyond 12 mm; Dahl friction 15 N with x_d = 1 mm (presliding stiffness
15 N / 1 mm = 15000 N/m). Dahl's state is checked against its closed-form loop branches and
against solve_ivp.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from trunklab.datagen.diagnosis.discovery import discover, library, write_discovered_effect
from trunklab.datagen.diagnosis.discovery_terms import _lowpass, dahl_state

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "foreign"))
import human_truth as ht  # noqa: E402

SHORT = ht.Protocol(force_levels_N=(60.0, 80.0, 100.0, 120.0, 140.0), duration_s=1.2, sample_rate_hz=500.0)


def one_mode_baseline(adapter):
    """A fitted one-mode approximation, no linear element, started at the FE's dominant mode."""
    from trunklab.datagen.diagnosis.fitting import FitProblem, fit
    from trunklab.datagen.diagnosis.linear_approximation import ModalApproximation
    from trunklab.datagen.diagnosis.linear_stage import static_compliance

    fit_units, _ = adapter.split()
    row = adapter.structure.rows(adapter.base_x0)
    read = row.phi if row.output is None else row.output
    i = int(np.argmax(row.phi * read / row.omega**2))
    structure = ModalApproximation(1, static_compliance(adapter, fit_units), adapter.dt_s)
    x0 = np.array([0.95, row.omega[i] / (2 * np.pi), row.zeta[i], 0.0, 0.05])
    model = adapter.with_structure(structure, x0)
    result = fit(FitProblem(model.base_names, x0, model.base_lower, model.base_upper, model.base_step,
                            lambda X: model.predict(fit_units, X, None, np.zeros(len(X))),
                            adapter.data(fit_units), adapter.sigma), max_nfev=60)
    return adapter.with_structure(structure, result.x)


@pytest.fixture(scope="module")
def discovered(tmp_path_factory):
    """discover() on a baseline of a foreign sdof case, once per case."""
    from trunklab.datagen.diagnosis.linear_stage import linear_stage
    from trunklab.datagen.diagnosis.run import load_human_measurements

    cache = {}

    def get(effect, strength, baseline="linear_stage"):
        key = (effect, strength, baseline)
        if key not in cache:
            path, _ = ht.write_case(tmp_path_factory.mktemp("case") / "m.csv", "sdof", effect, strength,
                                    protocol=SHORT)
            adapter, _ = load_human_measurements(path)
            if baseline == "linear_stage":
                fe, approx, _ = linear_stage(adapter)
                model = approx or fe
            else:
                model = one_mode_baseline(adapter)
            cache[key] = (discover(model, model.base_x0), model)
        return cache[key]

    return get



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
    result, _ = discovered(None, 0.0, baseline="one_mode")
    assert result is None


def test_maxwell_element_is_found_as_a_relaxation_at_its_time_constant(discovered):
    # The baseline's stiffness is refitted beside the terms, so the Maxwell force
    # k_M (u - z) shows as -k_M z (relax_u) or k_M (u - z) (relax_v): either way k_M, 0.2 s.
    result, _ = discovered("maxwell_relaxation", 0.5, baseline="one_mode")
    assert result is not None
    top = result["terms"][0]
    assert top["kind"] == "relaxation" and top["time_constant_s"] == pytest.approx(0.2)
    assert abs(abs(top["coefficient"]) - 3424.0) < 0.3 * 3424.0
    assert result["heldout_excess_explained"] >= 0.5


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


def _along(cls, u, v, dt, strength=1.0):
    """The effect's force along a sampled motion, its state carried step by step as the
    Newmark step carries it (no step at the first sample: the record starts at rest)."""
    from trunklab.effects import HumanEffectContext

    context = HumanEffectContext(7000.0, dt)
    effect = cls(strength)
    state = effect.initial_state(strength, (1,), context)
    out = []
    for n, (x, y) in enumerate(zip(u, v)):
        out.append(effect.force(strength, np.array([x]), np.array([y]), context, state)[0])
        if n:
            state = effect.advance(strength, np.array([x]), np.array([y]), context, state)
    return np.array(out)


def test_memory_delay_and_loop_terms_are_in_the_stateful_force(tmp_path, isolated_effect_registry):
    """Every kind of term with a state, written into the plug-in, gives along a motion the
    force that discovery's own (vectorised, whole-record) terms give."""
    from trunklab.datagen.effects.base import effect_class
    from trunklab.datagen.effects.plugins import load_plugins
    from trunklab.effects.testing import check_effect

    dt = 2e-3
    chosen = {"relax_v(0.2 s)": 3400.0, "relax_u(0.05 s)": -900.0, "u(t-40 ms)": 800.0,
              "dahl(z_c 2 mm)": 6000.0, "u^3": 2e6, "v": 30.0}
    terms = {t.name: t for t in library(dt, 0.020)}
    result = {"terms": [{"term": n, "kind": terms[n].kinds[0], "coefficient": c, "units": terms[n].units,
                         "ci95": [0.9 * c, 1.1 * c], "time_constant_s": terms[n].time_constant_s,
                         "displacement_m": terms[n].displacement_m, "code": terms[n].code}
                        for n, c in chosen.items()],
              "heldout_error": 0.01, "heldout_error_before": 0.05, "heldout_excess_explained": 0.9,
              "effect_file": None}
    path = write_discovered_effect(result, tmp_path / "memory.py")
    text = path.read_text()
    assert "relax_v(0.2 s)" in text and "sliding force 12 N" in text
    load_plugins([str(path)])
    cls = effect_class("discovered_effect", model="human")
    assert cls.is_stateful()
    t = np.arange(0.0, 1.2, dt)
    u = 0.02 * np.sin(2 * np.pi * 1.3 * t) * np.exp(-t) + 0.004 * np.sin(2 * np.pi * 7 * t)
    u[0] = 0.0  # from rest, as the model's records start
    v = np.gradient(u, dt)
    expected = sum(c * terms[n].phi(u, v, dt) for n, c in chosen.items())
    np.testing.assert_allclose(_along(cls, u, v, dt), expected, rtol=0, atol=1e-9 * np.abs(expected).max())
    np.testing.assert_allclose(_along(cls, u, v, dt, 0.0), 0.0)
    assert check_effect(cls).passed


def test_an_older_loop_entry_without_its_displacement_still_writes(tmp_path, isolated_effect_registry):
    from trunklab.datagen.effects.base import effect_class
    from trunklab.datagen.effects.plugins import load_plugins

    result = {"terms": [{"term": "dahl(z_c 1 mm)", "kind": "hysteresis", "coefficient": 15000.0,
                         "units": "N/m", "ci95": [14000.0, 16000.0], "time_constant_s": None}],
              "heldout_error": 0.01, "heldout_error_before": 0.05, "heldout_excess_explained": 0.9,
              "effect_file": None}
    load_plugins([str(write_discovered_effect(result, tmp_path / "old.py"))])
    cls = effect_class("discovered_effect", model="human")
    u = np.linspace(0.0, 0.005, 11)
    np.testing.assert_allclose(_along(cls, u, 0 * u, 1e-3), 15000.0 * dahl_state(u, 1e-3), atol=1e-9)


def test_dahl_state_follows_its_closed_form_loop_branches():
    # From rest up to u_max: z = z_c (1 - exp(-u / z_c)); back down from there:
    # z = -z_c + (z_top + z_c) exp(-(u_max - u) / z_c). Exact for any sampling.
    z_c, u_max = 1e-3, 4e-3
    up = np.linspace(0.0, u_max, 17)
    down = np.linspace(u_max, -u_max, 40)[1:]
    z = dahl_state(np.concatenate([up, down]), z_c)
    z_top = z_c * (1 - np.exp(-u_max / z_c))
    assert np.max(np.abs(z[: up.size] - z_c * (1 - np.exp(-up / z_c)))) < 1e-12 * z_c
    assert np.max(np.abs(z[up.size:] - (-z_c + (z_top + z_c) * np.exp(-(u_max - down) / z_c)))) < 1e-12 * z_c
    # Rate independence: the same path sampled ten times finer gives the same loop.
    fine = dahl_state(np.concatenate([np.linspace(0.0, u_max, 161), np.linspace(u_max, -u_max, 391)[1:]]), z_c)
    assert abs(fine[-1] - z[-1]) < 1e-12 * z_c and abs(fine[160] - z[up.size - 1]) < 1e-12 * z_c
    assert np.all(np.abs(z) < z_c)


def test_dahl_state_is_the_presliding_ode_along_a_smooth_motion():
    from scipy.integrate import solve_ivp

    z_c, dt = 5e-4, 1e-3
    t = np.arange(0.0, 2.0, dt)

    def u_of(tt):
        return 0.01 * np.sin(2 * np.pi * tt) * np.exp(-0.5 * tt)

    def rhs(tt, z):
        h = 1e-7  # v by central difference of the smooth u, independent of the sampling
        v = (u_of(tt + h) - u_of(tt - h)) / (2 * h)
        return [v * (1 - np.sign(v) * z[0] / z_c)]

    ref = solve_ivp(rhs, (0.0, t[-1]), [0.0], t_eval=t, rtol=1e-10, atol=1e-13, max_step=dt / 4).y[0]
    z = dahl_state(u_of(t), z_c)
    assert np.max(np.abs(z - ref)) < 2e-3 * z_c


def test_stops_and_loops_scale_with_the_motion():
    dt = 2e-3
    assert not any(t.name.startswith(("(u-", "dahl")) for t in library(dt))
    terms = {t.name: t for t in library(dt, 0.020)}
    stop = terms["(u-10 mm)_+"]
    u = np.array([-0.01, 0.0, 0.009, 0.011, 0.03])
    assert np.allclose(stop.phi(u, 0 * u, dt), [0.0, 0.0, 0.0, 0.001, 0.02])
    assert stop.kinds == ("stiffening", "softening") and stop.displacement_m == pytest.approx(0.010)
    assert np.allclose(eval(stop.code, {"np": np, "u": u}), stop.phi(u, 0 * u, dt))
    loops = [t for t in terms.values() if t.name.startswith("dahl")]
    assert loops and all(t.code is None and t.kinds == ("hysteresis", "other") for t in loops)
    assert max(t.displacement_m for t in loops) < 0.020  # each loop saturates within the motion
    # Twice the motion, twice the gaps: the grid follows the trunk, not a fixed millimetre scale.
    assert "(u-20 mm)_+" in {t.name for t in library(dt, 0.040)}


def test_contact_stop_is_found_as_a_one_sided_stiffening(discovered):
    result, _ = discovered("contact_stop", 3.0, baseline="one_mode")
    assert result is not None
    assert result["dominant_kind"] == "stiffening"
    top = max(result["terms"], key=lambda t: t["heldout_chi2_cost"])
    assert top["term"].startswith("(u-") and 0.008 <= top["displacement_m"] <= 0.016
    assert result["heldout_excess_explained"] >= 0.5


def test_dahl_friction_is_found_as_a_hysteresis(discovered):
    result, _ = discovered("dahl_friction", 15.0, baseline="one_mode")
    assert result is not None
    assert result["dominant_kind"] == "hysteresis"
    assert result["heldout_excess_explained"] >= 0.5
    # The loops' sliding forces (coefficient * z_c) add up near the planted 15 N.
    sliding = sum(t["coefficient"] * t["displacement_m"] for t in result["terms"] if t["term"].startswith("dahl"))
    assert 7.5 < sliding < 30.0


def test_a_loop_and_a_stop_are_both_in_the_force(tmp_path, isolated_effect_registry):
    from trunklab.datagen.effects.base import effect_class
    from trunklab.datagen.effects.plugins import load_plugins

    result = {"terms": [
        {"term": "dahl(z_c 1 mm)", "kind": "hysteresis", "coefficient": 15000.0, "units": "N/m",
         "ci95": [14000.0, 16000.0], "time_constant_s": None, "displacement_m": 0.001, "code": None},
        {"term": "(u-12 mm)_+", "kind": "stiffening", "coefficient": 20000.0, "units": "N/m",
         "ci95": [19000.0, 21000.0], "time_constant_s": None, "displacement_m": 0.012,
         "code": "np.maximum(u - 0.012, 0.0)"}],
        "heldout_error": 0.01, "heldout_error_before": 0.05, "heldout_excess_explained": 0.9,
        "effect_file": None}
    text = write_discovered_effect(result, tmp_path / "loop.py").read_text()
    assert "dahl(z_c 1 mm)" in text and "sliding force 15 N" in text and "presliding" in text
    load_plugins([str(tmp_path / "loop.py")])
    cls = effect_class("discovered_effect", model="human")
    u = np.array([0.0, 0.011, 0.013, 0.02, 0.015])
    expected = 20000.0 * np.maximum(u - 0.012, 0.0) + 15000.0 * dahl_state(u, 0.001)
    np.testing.assert_allclose(_along(cls, u, 0 * u, 1e-3), expected, rtol=0, atol=1e-9)


def test_the_discovered_loop_refitted_as_a_plugin_lowers_the_heldout_error(discovered, tmp_path,
                                                                           isolated_effect_registry):
    """End to end on foreign Dahl friction: discover against a one-mode baseline, write the
    plug-in (loops and relaxation carried as states), load it, and refit it as ``--add`` does
    (the core's candidate refit, the baseline's parameters free beside its strength)."""
    from trunklab.datagen.diagnosis.core import run_diagnosis
    from trunklab.datagen.diagnosis.loop import HumanDiagnosis
    from trunklab.datagen.effects.base import effect_class
    from trunklab.datagen.effects.plugins import load_plugins

    result, model = discovered("dahl_friction", 15.0, baseline="one_mode")
    assert any(t["code"] is None for t in result["terms"])  # a term with a state is in it
    load_plugins([str(write_discovered_effect(result, tmp_path / "discovered_effect.py"))])
    assert effect_class("discovered_effect", model="human").is_stateful()
    model.candidates = ()
    report = run_diagnosis(HumanDiagnosis(model), add="discovered_effect", progress=False)
    refit = report["with_effect"]
    assert refit["effect"] == "discovered_effect" and refit["added_by_user"]
    assert abs(refit["strength"] - 1.0) < 0.2  # the discovered force, as discovered
    before = report["baseline"]["heldout_error"]
    assert refit["heldout_error"] < 0.5 * before
    assert refit["heldout_error"] < 1.5 * result["heldout_error"]


def test_the_effect_file_holds_the_accepted_effects_beside_the_terms(tmp_path, isolated_effect_registry):
    """Strength 1 is the whole missing force: the accepted library effects (Dahl's with its own
    state) at their refitted strengths, plus the discovered terms; a negative refitted
    strength (a term taking over part of an accepted effect) is evaluated as written."""
    from trunklab.datagen.effects.base import diagnosis_candidates, effect_class
    from trunklab.datagen.effects.plugins import load_plugins
    from trunklab.effects import make_effect

    dt = 1e-3
    result = {"terms": [{"term": "u(t-20 ms)", "kind": "delayed_feedback", "coefficient": -40.0, "units": "N/m",
                         "ci95": [-45.0, -35.0], "time_constant_s": 0.02, "displacement_m": None, "code": None}],
              "accepted_effects": [{"effect": "coulomb_friction", "strength": -3.0},
                                   {"effect": "dahl_friction", "strength": 4.0}],
              "heldout_error": 0.01, "heldout_error_before": 0.05, "heldout_excess_explained": 0.9,
              "effect_file": None}
    text = write_discovered_effect(result, tmp_path / "whole.py").read_text()
    assert "coulomb_friction at strength -3.0" in text
    load_plugins([str(tmp_path / "whole.py")])
    cls = effect_class("discovered_effect", model="human")
    assert "discovered_effect" not in diagnosis_candidates("human")  # --add refits it
    t = np.arange(0.0, 0.6, dt)
    u = 0.01 * np.sin(2 * np.pi * 2 * t)
    v = np.gradient(u, dt)
    friction = make_effect("coulomb_friction", 0.0)
    expected = (-40.0 * np.concatenate([np.zeros(20), u[:-20]])
                + friction.force(-3.0, u, v, None) + 4.0 * dahl_state(u, 0.002) / 0.002)
    np.testing.assert_allclose(_along(cls, u, v, dt), expected, rtol=0, atol=1e-9)


def test_a_stop_after_an_accepted_stiffening_is_found_through_the_models_tangent(tmp_path):
    """The contact stop, strain_stiffening accepted first (as the stepwise search does): the
    columns are the whole model's tangent responses, so the stop's stiffness comes back near
    the planted 3 k = 20.5 kN/m (with the linear baseline's H alone nothing passed here, and
    on the full record the stop came back at a third of it)."""
    from trunklab.datagen.diagnosis.core import run_diagnosis
    from trunklab.datagen.diagnosis.loop import HumanDiagnosis
    from trunklab.datagen.diagnosis.run import load_human_measurements

    path, _ = ht.write_case(tmp_path / "m.csv", "sdof", "contact_stop", 3.0, protocol=SHORT)
    adapter, _ = load_human_measurements(path)
    model = one_mode_baseline(adapter)
    model.candidates = ("strain_stiffening",)
    w = run_diagnosis(HumanDiagnosis(model), None, progress=False)["with_effect"]
    step = model.with_accepted("strain_stiffening", w["strength"], [w["parameters"][n] for n in model.base_names])
    result = discover(step, step.base_x0)
    assert result is not None and result["dominant_kind"] == "stiffening"
    assert result["accepted_effects"][0]["effect"] == "strain_stiffening"
    stop = next(t for t in result["terms"] if t["term"].startswith("(u-"))
    assert 0.010 <= stop["displacement_m"] <= 0.014
    assert 0.6 * 20543.0 < stop["coefficient"] < 1.2 * 20543.0
    assert result["heldout_excess_explained"] >= 0.9
