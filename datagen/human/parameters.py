"""Effective trunk parameters that calibration adjusts.

Contract: :class:`TrunkParameters` is a frozen dataclass of dimensionless scales and a modal
damping ratio. ``stiffness_scale`` multiplies the stiffness of the soft tissues (muscle
elements, intervertebral discs, cervical column); bone and cartilage stay nominal.
``mass_scale`` multiplies every lumped mass and rotary inertia. ``damping_ratio`` is the
viscous damping ratio of the dominant T8 mode (Rayleigh damping, see ``trunklab.datagen.human.damping``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trunklab.datagen.errors import InputError


@dataclass(frozen=True)
class TrunkParameters:
    stiffness_scale: float = 1.0
    mass_scale: float = 1.0
    damping_ratio: float = 0.2

    def validate(self) -> "TrunkParameters":
        for field_name, value, lo, hi in (
            ("stiffness_scale", self.stiffness_scale, 0.0, math.inf),
            ("mass_scale", self.mass_scale, 0.0, math.inf),
            ("damping_ratio", self.damping_ratio, 0.0, 1.0),
        ):
            if not math.isfinite(value) or not lo < value < hi:
                raise InputError(f"{field_name}: {value!r} must lie in ({lo:g}, {hi:g})")
        return self
