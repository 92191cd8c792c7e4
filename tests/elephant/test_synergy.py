"""The reaching synergy: what its nine numbers mean, checked against the programme."""

from __future__ import annotations

import numpy as np

from trunklab.datagen.elephant.dynamics import CONTROL_HZ
from trunklab.datagen.elephant.synergy import KPA, Synergy, muscle_areas_m2, synergy_programme
from trunklab.datagen.elephant.synthetic import draw_synergy, reaching_programme
from trunklab.datagen.elephant.trunk import ElephantTrunk

TRUNK = ElephantTrunk()


def test_programme_moves_from_tone_to_target_and_holds():
    s = Synergy(tone_long_kPa=120, tone_radial_kPa=20, bend_kPa=200, centre=0.6, width=0.25,
                radial_kPa=250, relaxed_kPa=5, floor_kPa=0, rise=0.5)
    a_long, a_rad = muscle_areas_m2(TRUNK)
    prog = synergy_programme(s, TRUNK, 2.0)
    assert prog.shape == (int(2.0 * CONTROL_HZ), 9, 3)
    np.testing.assert_allclose(prog[0, :, 0], 0.0)
    np.testing.assert_allclose(prog[0, :, 1], 120 * KPA * a_long)
    np.testing.assert_allclose(prog[0, :, 2], 20 * KPA * a_rad)
    arc = (np.arange(9) + 0.5) / 9
    bump = 200 * KPA * a_long * np.exp(-0.5 * ((arc - 0.6) / 0.25) ** 2)
    held = prog[int(0.5 * 2.0 * CONTROL_HZ):]  # after the rise: the target, constant
    np.testing.assert_allclose(held[:, :, 0], np.broadcast_to(bump, held[:, :, 0].shape))
    np.testing.assert_allclose(held[-1, :, 2], 250 * KPA * a_rad)
    np.testing.assert_allclose(held[-1, :, 1], 0.5 * bump + 5 * KPA * a_long)
    # The ventral longitudinal rod (F_mL - dF_L / 2) never pushes.
    assert np.all(prog[:, :, 1] >= 0.5 * prog[:, :, 0] - 1e-12)


def test_floor_keeps_a_pure_bend_at_its_tone():
    s = Synergy(130, 20, 100, 0.5, 0.3, 20, 2, 130, 0.8)
    a_long, _ = muscle_areas_m2(TRUNK)
    prog = synergy_programme(s, TRUNK, 1.0)
    assert np.all(prog[:, :, 1] >= 130 * KPA * a_long - 1e-9)


def test_generator_draws_are_the_synergy_it_documents():
    rng_a, rng_b = np.random.default_rng(7), np.random.default_rng(7)
    for cls in ("B", "BE"):
        s = draw_synergy(rng_a, cls)
        np.testing.assert_array_equal(reaching_programme(rng_b, TRUNK, cls, 1.5),
                                      synergy_programme(s, TRUNK, 1.5))
        assert (s.floor_kPa == s.tone_long_kPa) == (cls == "B")
    assert Synergy.from_array(s.as_array()) == s


def test_radial_contraction_is_uniform_by_default_and_a_gaussian_bump_when_localised():
    a_long, a_rad = muscle_areas_m2(TRUNK)
    arc = (np.arange(9) + 0.5) / 9
    uniform = Synergy(130, 20, 165, 0.6, 0.275, 250, 6, 0, 0.8)
    held = synergy_programme(uniform, TRUNK, 1.0)[-1, :, 2]
    np.testing.assert_array_equal(held, 250 * KPA * a_rad)  # exactly: sharpness 0 multiplies by 1
    localised = Synergy(130, 20, 165, 0.6, 0.275, 250, 6, 0, 0.8, radial_centre=0.3, radial_sharpness=16.0)
    prog = synergy_programme(localised, TRUNK, 1.0)
    bump = np.exp(-0.5 * 16.0 * (arc - 0.3) ** 2)
    np.testing.assert_allclose(prog[-1, :, 2], (20 + (250 - 20) * bump) * KPA * a_rad)
    np.testing.assert_allclose(prog[0, :, 2], 20 * KPA * a_rad)  # the tone at the start, everywhere
    # The bending and longitudinal channels do not depend on where the radial muscles act.
    np.testing.assert_array_equal(prog[:, :, :2], synergy_programme(uniform, TRUNK, 1.0)[:, :, :2])
