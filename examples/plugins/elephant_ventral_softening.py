"""An elephant-trunk plug-in effect: a ventral side softer than the dorsal one.

The ventral skin of the trunk is folded and its longitudinal tissue is arranged differently
from the dorsal side's; a rod model with one modulus for both sides misses that. Pass this
file to the commands that run the model:

    trunklab synth elephant --effects examples/plugins/elephant_ventral_softening.py \\
        --hidden ventral_softening=0.5 --seed 1 --out meas.csv
    trunklab diagnose elephant --effects examples/plugins/elephant_ventral_softening.py \\
        --measurements meas.csv --out diag

Physics: the ventral longitudinal rods get E (1 - s); every other rod keeps E. It uses the
elephant family's modulus hook, which the compiled rod kernel reads (strength 0 gives the
baseline's arrays bit for bit).
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.effects import ElephantEffect


@dataclass(frozen=True)
class VentralSoftening(ElephantEffect):
    name: ClassVar[str] = "ventral_softening"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 0.6)
    typical: ClassVar[float] = 0.2

    def modulus_factor(self, arc_fraction, rod_family, rod_kind):
        return np.where(np.asarray(rod_kind) == "ventral", 1.0 - self.strength, 1.0)
