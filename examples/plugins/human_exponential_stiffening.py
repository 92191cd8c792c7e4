"""A human-trunk plug-in effect: tissue that stiffens exponentially as it is stretched (Fung's law).

Pass this file to the commands that run the model, and the effect is available by name:

    trunklab synth human --effects examples/plugins/human_exponential_stiffening.py \\
        --hidden exponential_stiffening=0.5 --seed 1 --out meas.csv
    trunklab diagnose human --effects examples/plugins/human_exponential_stiffening.py \\
        --measurements meas.csv --out diag

Physics: the restoring force at T8 gains s * k * u_ref * (exp(u/u_ref) - 1 - u/u_ref) for
forward displacement u > 0 (k the trunk's static T8 stiffness, u_ref = 20 mm) and nothing
backwards: the posterior tissue is stretched only when T8 moves forward. Unlike the library's
symmetric ``strain_stiffening`` (cubic), it grows as u^2 / (2 u_ref) at small strain. Only
``force`` is written: the derivatives the Newmark step needs come from the contract's
finite-difference default. Check it with
``trunklab.effects.testing.check_effect(ExponentialStiffening)``.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.effects import HumanEffect


@dataclass(frozen=True)
class ExponentialStiffening(HumanEffect):
    name: ClassVar[str] = "exponential_stiffening"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 5.0)
    typical: ClassVar[float] = 0.3
    reference_displacement_m: ClassVar[float] = 0.020

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        ref = self.reference_displacement_m
        stretch = np.maximum(displacement_m, 0.0) / ref
        return strength * context.static_t8_stiffness_N_per_m * ref * np.expm1(stretch) - (
            strength * context.static_t8_stiffness_N_per_m * ref * stretch)
