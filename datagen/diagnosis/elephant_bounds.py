"""Warnings for elephant fits that end at a bound of their range.

Contract: :func:`programme_bound_warnings(programmes)` (``{trial: {number name: value}}``,
as a report's ``force_programmes``) gives one line per trial and force-programme number
left at a bound that is not a physical limit, and
:func:`calibration_bound_warnings(values, lower, upper, names)` one per calibrated global
parameter at a bound. Both are empty for fits inside their ranges.

Which bounds count: a muscle stress of 0 is physical (tension only, a relaxed muscle), and
so is a uniform radial contraction (sharpness 0); a stress at its upper bound means the
backbone asks for more force than a trunk's muscles give, and a bump centre at the edge of
its window puts the bend beyond the trunk. Either says the fit is not to be trusted: the
data may be in wrong units (millimetres read as metres), or not a trunk.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.metrics import bound_side
from trunklab.datagen.elephant.synergy import SYNERGY_LOWER, SYNERGY_NAMES, SYNERGY_UPPER

# Per number: (the lower bound counts, the upper bound counts).
_COUNTED = {name: (False, True) for name in SYNERGY_NAMES if name.endswith("_kPa")}
_COUNTED.update({"centre": (True, True), "width": (True, True), "rise": (True, False),
                 "radial_centre": (False, False), "radial_sharpness": (False, True)})
_TOL = 1e-6


def programme_bound_warnings(programmes: dict) -> list[str]:
    out = []
    for name, numbers in programmes.items():
        for j, key in enumerate(SYNERGY_NAMES):
            low, high = _COUNTED.get(key, (True, True))
            value = numbers.get(key)
            if value is None:
                continue
            side = bound_side(value, SYNERGY_LOWER[j], SYNERGY_UPPER[j], _TOL)
            if side and (low if side == "lower" else high):
                out.append(f"trial {name}: force programme {key} = {value:.4g} sits at the {side} bound of "
                           f"its range [{SYNERGY_LOWER[j]:g}, {SYNERGY_UPPER[j]:g}]; the backbone may be in "
                           "wrong units or not a trunk")
    return out


def calibration_bound_warnings(values, lower, upper, names) -> list[str]:
    out = []
    for name, v, lo, hi in zip(names, values, lower, upper):
        side = bound_side(v, lo, hi)
        if side:
            out.append(f"calibration: {name.removeprefix('log_')} = {np.exp(v):.4g} sits at the {side} bound of its range "
                       f"[{np.exp(lo):.4g}, {np.exp(hi):.4g}]; the reference may be in wrong units or not a trunk")
    return out
