"""Every elephant effect: strength 0 is the baseline bit for bit, the response is continuous
in strength, and each does what its documentation says."""

import numpy as np
import pytest

from trunklab.datagen.effects.base import effect_names, make_effect
from trunklab.datagen.elephant import ElephantTrunk, simulate_batch
from trunklab.datagen.elephant.dynamics import default_time_step
from trunklab.datagen.elephant.synthetic import reaching_programme
from trunklab.datagen.errors import InputError

NAMES = ["anisotropic_stiffness", "hydrostatic_pressure", "stiffness_gradient", "tissue_viscosity"]


def test_registered():
    assert set(NAMES) <= set(effect_names("elephant"))


def _reach():
    trunk = ElephantTrunk()
    return reaching_programme(np.random.default_rng(3), trunk, "BE", 0.2)[None]


@pytest.mark.parametrize("name", NAMES)
def test_zero_strength_is_baseline_and_continuous(name):
    base = ElephantTrunk()
    null = ElephantTrunk(effects=(make_effect(name, 0.0),))
    assert np.array_equal(base.rod_stiffness_N_m, null.rod_stiffness_N_m)
    assert np.array_equal(base.rod_damping_N_s_m, null.rod_damping_N_s_m)
    ref = simulate_batch(base, _reach(), 0.1).positions_m
    assert np.array_equal(simulate_batch(null, _reach(), 0.1).positions_m, ref)
    typical = make_effect(name, 0.0).typical
    # One time step for all runs (stable for every one of them), so only physics differs.
    dt = min(default_time_step(base), default_time_step(ElephantTrunk(effects=(make_effect(name, typical),))))
    ref = simulate_batch(base, _reach(), 0.1, dt_s=dt).positions_m
    gaps = []
    for s in (typical, typical / 4):
        trunk = ElephantTrunk(effects=(make_effect(name, s),))
        run = simulate_batch(trunk, _reach(), 0.1, dt_s=dt).positions_m
        gaps.append(np.abs(run - ref).max())
    assert gaps[0] > 0 and gaps[1] < 0.5 * gaps[0]  # shrinks with strength


def test_stiffness_gradient_is_linear_to_the_tip():
    trunk = ElephantTrunk(effects=(make_effect("stiffness_gradient", 0.5),))
    frac = trunk.topology.rod_arc_m / trunk.length_m
    assert trunk.rod_youngs_modulus_Pa == pytest.approx(1e6 * (1 - 0.5 * frac))


def test_anisotropy_and_viscosity_hooks():
    aniso = ElephantTrunk(effects=(make_effect("anisotropic_stiffness", 0.3),))
    kind = aniso.topology.rod_kind
    assert np.allclose(aniso.rod_youngs_modulus_Pa[kind == "radial"], 0.7e6)
    assert np.allclose(aniso.rod_youngs_modulus_Pa[kind == "dorsal"], 1e6)
    visc = ElephantTrunk(effects=(make_effect("tissue_viscosity", 0.004),))
    assert visc.rod_damping_N_s_m == pytest.approx((0.004 + 5e-4) * visc.rod_stiffness_N_m)


@pytest.mark.parametrize("name,strength", [("stiffness_gradient", 1.0), ("tissue_viscosity", -0.1),
                                           ("anisotropic_stiffness", float("nan"))])
def test_out_of_range_strength(name, strength):
    with pytest.raises(InputError):
        make_effect(name, strength)
