"""The reaching synergy: a point-to-point force programme described by eleven numbers.

Contract: :func:`synergy_programme` maps a :class:`Synergy` (muscle stresses in kPa, shape
numbers on the arc fraction x = s / length in [0, 1]) and a duration to per-segment control
samples ``(n_ctrl, 9, 3) = (dF_L, F_mL, F_R)`` in newtons at CONTROL_HZ. It is the force
model both of the synthetic reaching trials (:mod:`trunklab.datagen.elephant.synthetic`, which draws
the numbers at random) and of the elephant diagnosis (which fits them per trial, because
forces are never measured).

The programme. Stresses act on the rest area of the rods that carry them (longitudinal rod
area for dF_L and F_mL, radial rod area for F_R). The trunk starts in the resting tone
(F_mL = ``tone_long``, F_R = ``tone_radial``, dF_L = 0) and moves by a minimum-jerk blend
b(t) over the first ``rise`` fraction of the duration to the target, then holds:

* bending: dF_L(x) = b(t) * ``bend`` * exp(-(x - ``centre``)^2 / (2 ``width``^2)), a
  Gaussian bump along the trunk, dorsal side only;
* radial contraction: F_R = ``tone_radial`` + b(t) (``radial`` - ``tone_radial``) g(x), with
  g(x) = exp(-``radial_sharpness`` (x - ``radial_centre``)^2 / 2): uniform along the trunk
  at sharpness 0 (the default, and the synthetic trials' law), localised around
  ``radial_centre`` otherwise (sharpness = 1 / width^2, so that its effect is of first
  order at 0 and a fit started uniform can leave it) (a muscular hydrostat elongates where its radial muscles contract, and a reach
  can elongate one region only);
* longitudinal: target max(``floor``, dF_L / 2 + ``relaxed``), blended from the tone and
  never below dF_L / 2 (so the ventral rod never pushes).

A pure bend keeps F_R at its tone and the longitudinal muscles at least at their tone
(``floor`` = ``tone_long``); a bend with elongation contracts the radial muscles while the
longitudinal ones relax (``floor`` = 0), the muscular-hydrostat antagonism that seed 001
describes. Eleven numbers fix a reach; nothing else about the forces is assumed.

Why the localisation: trunks that elongate only part of their length (the peer-simulated
reaches of ``tests/foreign/elephant_truth.py``, an active strain in a bump) were fitted
with uniform radial contraction at chi^2 7-17 per sample against 1.3-2.8 for their pure
bends, and that misfit hid a planted stiffness gradient.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields

import numpy as np

from trunklab.datagen.elephant.dynamics import CONTROL_HZ
from trunklab.datagen.elephant.reaching import minimum_jerk
from trunklab.datagen.elephant.trunk import ElephantTrunk

KPA = 1.0e3


@dataclass(frozen=True)
class Synergy:
    """One reach's force programme (stresses in kPa; centre, width on the arc fraction)."""

    tone_long_kPa: float
    tone_radial_kPa: float
    bend_kPa: float
    centre: float
    width: float
    radial_kPa: float
    relaxed_kPa: float
    floor_kPa: float
    rise: float = 0.8
    radial_centre: float = 0.5
    radial_sharpness: float = 0.0  # 1 / width^2 of the radial bump on the arc fraction; 0 = uniform

    def as_array(self) -> np.ndarray:
        return np.array(astuple(self), dtype=float)

    @classmethod
    def from_array(cls, values) -> "Synergy":
        return cls(*(float(v) for v in np.asarray(values, dtype=float)))


SYNERGY_NAMES = tuple(f.name for f in fields(Synergy))
# Physical bounds of each number (stresses >= 0; the bump inside a trunk-scaled window).
SYNERGY_LOWER = np.array([0.0, 0.0, 0.0, -0.2, 0.05, 0.0, 0.0, 0.0, 0.2, -0.2, 0.0])
SYNERGY_UPPER = np.array([500.0, 500.0, 800.0, 1.2, 1.0, 800.0, 500.0, 500.0, 1.0, 1.2, 100.0])


def muscle_areas_m2(trunk: ElephantTrunk) -> tuple[np.ndarray, np.ndarray]:
    """Rest area of one longitudinal rod and of one radial rod per segment, (9,) each."""
    t = trunk.topology
    longitudinal = t.rod_area_m2[t.rod_kind == "dorsal"]
    radial = np.array([t.rod_area_m2[(t.rod_kind == "radial") & (t.rod_segment == s)][0]
                       for s in range(trunk.n_segments)])
    return longitudinal, radial


def synergy_programme(synergy: Synergy, trunk: ElephantTrunk, duration_s: float,
                      n_ctrl: int | None = None) -> np.ndarray:
    """Control samples (n_ctrl, 9, 3) in N; ``n_ctrl`` defaults to duration * CONTROL_HZ
    (a longer programme holds the target after the duration)."""
    s = synergy
    a_long, a_rad = muscle_areas_m2(trunk)
    nseg = a_long.size
    arc = (np.arange(nseg) + 0.5) / nseg
    bend = s.bend_kPa * KPA * a_long * np.exp(-0.5 * ((arc - s.centre) / s.width) ** 2)
    tone_ml, tone_r = s.tone_long_kPa * KPA * a_long, s.tone_radial_kPa * KPA * a_rad
    radial = s.radial_kPa * KPA * a_rad
    localised = np.exp(-0.5 * s.radial_sharpness * (arc - s.radial_centre) ** 2)  # exactly 1 at 0
    longitudinal = np.maximum(s.floor_kPa * KPA * a_long, 0.5 * bend + s.relaxed_kPa * KPA * a_long)
    n = int(round(duration_s * CONTROL_HZ)) if n_ctrl is None else int(n_ctrl)
    blend = minimum_jerk(np.arange(n) / (s.rise * duration_s * CONTROL_HZ))[:, None]
    d_fl = blend * bend
    f_r = tone_r + blend * (radial - tone_r) * localised
    f_ml = np.maximum(tone_ml + blend * (longitudinal - tone_ml), 0.5 * d_fl)
    return np.stack([d_fl, f_ml, f_r], axis=-1)
