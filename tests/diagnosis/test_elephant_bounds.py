"""Elephant fits at a bound of their range are named, physical limits are not."""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.elephant_bounds import calibration_bound_warnings, programme_bound_warnings
from trunklab.datagen.diagnosis.elephant_calibration import LOWER, PARAMETERS, UPPER
from trunklab.datagen.elephant.synergy import SYNERGY_NAMES, SYNERGY_UPPER, Synergy

def _named(numbers) -> dict:
    return dict(zip(SYNERGY_NAMES, map(float, numbers)))


INSIDE = Synergy(130.0, 20.0, 200.0, 0.6, 0.275, 250.0, 6.0, 0.0, 0.8).as_array()  # floor 0: relaxed


def test_a_programme_inside_its_range_and_relaxed_muscles_warn_nothing():
    relaxed = INSIDE.copy()
    relaxed[[0, 1, 6, 7]] = 0.0  # tension-only muscles at rest are physical, not a bound hit
    assert programme_bound_warnings({"a": _named(INSIDE), "b": _named(relaxed)}) == []


def test_a_stress_at_its_upper_bound_and_a_bend_beyond_the_trunk_are_named():
    x = INSIDE.copy()
    bend, centre = SYNERGY_NAMES.index("bend_kPa"), SYNERGY_NAMES.index("centre")
    x[bend], x[centre] = SYNERGY_UPPER[bend], 1.2
    warnings = programme_bound_warnings({"reach 3": _named(x)})
    assert len(warnings) == 2
    assert warnings[0].startswith("trial reach 3: force programme bend_kPa = 800 sits at the upper bound")
    assert "centre = 1.2 sits at the upper bound" in warnings[1]


def test_a_calibrated_modulus_at_its_bound_is_named_in_its_own_units():
    inside = np.log([9e5, 1e6, 1.1e6, 2.0])
    assert calibration_bound_warnings(inside, LOWER, UPPER, PARAMETERS) == []
    at_top = inside.copy()
    at_top[2] = UPPER[2]
    (warning,) = calibration_bound_warnings(at_top, LOWER, UPPER, PARAMETERS)
    assert warning.startswith("calibration: youngs_modulus_tip = 1e+07 sits at the upper bound")
