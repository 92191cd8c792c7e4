"""A human-trunk plug-in effect: soft tissue that stiffens with strain (a J-shaped curve).

Pass this file to the commands that run the model, and the effect is available by name:

    trunklab synth human --effects examples/plugins/human_cubic_stiffening.py \\
        --hidden cubic_stiffening=0.5 --seed 1 --out meas.csv
    trunklab diagnose human --effects examples/plugins/human_cubic_stiffening.py \\
        --measurements meas.csv --out diag

Physics: the restoring force at T8 gains s * k * u^3 / u_ref^2 (k the trunk's static T8
stiffness, u_ref = 20 mm), so at 20 mm of anterior displacement the trunk is (1 + s) times as
stiff as at small ones. Only ``force`` is written: the derivatives the Newmark step needs
come from the contract's finite-difference default. Check it with
``trunklab.effects.testing.check_effect(CubicStiffening)``.
"""

from dataclasses import dataclass
from typing import ClassVar

from trunklab.effects import HumanEffect


@dataclass(frozen=True)
class CubicStiffening(HumanEffect):
    name: ClassVar[str] = "cubic_stiffening"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 5.0)
    typical: ClassVar[float] = 0.3
    reference_displacement_m: ClassVar[float] = 0.020

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        u = displacement_m
        return strength * context.static_t8_stiffness_N_per_m * u**3 / self.reference_displacement_m**2
