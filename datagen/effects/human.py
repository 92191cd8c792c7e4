"""Human-trunk effects: nonlinear forces that act at T8 inside the modal Newmark dynamics.

Contract: each effect is a frozen :class:`~datagen.effects.base.Effect` with model "human"
and a method ``t8_force(displacement_m, velocity_m_per_s, context)`` returning the extra
internal force at T8 (N, positive resisting forward motion) and its partial derivatives
with respect to T8's anterior displacement and velocity. The force is applied at T8 against
the external push and projected on the modes; each Newmark step solves it with a scalar
Newton iteration (``datagen.human.nonlinear``). At strength 0 the force is identically zero,
and the trunk takes the linear filter path, so the baseline is reproduced exactly.

Strength scales, chosen so that a ``typical`` strength changes a 90–120 N step response
(T8 overshoot 18–30 mm, peak speed about 0.2 m/s) by a few to tens of percent:

- ``stiffness_softening`` (dimensionless): the restoring force at T8 loses the fraction
  s·u²/(u_ref² + u²) of the linear static stiffness, u_ref = 20 mm. Cubic (s·k·u³/u_ref²) at
  small amplitude, bounded at large amplitude (tangent stiffness stays positive for s < 0.88).
  Fingerprint: frequency falls and the response per newton rises with amplitude.
- ``quadratic_damping`` (N·s²/m²): a velocity-squared force c₂·v·|v|, like the drag of
  soft tissue and viscera. Fingerprint: equivalent damping rises with amplitude.
- ``coulomb_friction`` (N): dry friction F_c·tanh(v/v_ε) with v_ε = 5 mm/s, the smooth
  regularisation that keeps the response continuous in strength. Fingerprint: a linear decay
  envelope, equivalent damping that falls with amplitude.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from datagen.effects.base import Effect


@dataclass(frozen=True)
class HumanEffectContext:
    """What an effect may read from the linear model it modifies."""

    static_t8_stiffness_N_per_m: float


@dataclass(frozen=True)
class HumanEffect(Effect):
    model: ClassVar[str] = "human"

    def t8_force(self, displacement_m, velocity_m_per_s, context: HumanEffectContext):
        raise NotImplementedError


@dataclass(frozen=True)
class StiffnessSoftening(HumanEffect):
    name: ClassVar[str] = "stiffness_softening"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 0.8)
    typical: ClassVar[float] = 0.1
    reference_displacement_m: ClassVar[float] = 0.020

    def t8_force(self, displacement_m, velocity_m_per_s, context):
        u = displacement_m
        k = context.static_t8_stiffness_N_per_m
        ref2 = self.reference_displacement_m**2
        denom = ref2 + u * u
        force = -self.strength * k * u**3 / denom
        d_du = -self.strength * k * u * u * (3.0 * ref2 + u * u) / denom**2
        return force, d_du, np.zeros_like(u)


@dataclass(frozen=True)
class QuadraticDamping(HumanEffect):
    name: ClassVar[str] = "quadratic_damping"
    units: ClassVar[str] = "N*s^2/m^2"
    allowed: ClassVar[tuple[float, float]] = (0.0, 5000.0)
    typical: ClassVar[float] = 150.0

    def t8_force(self, displacement_m, velocity_m_per_s, context):
        v = velocity_m_per_s
        return self.strength * v * np.abs(v), np.zeros_like(v), 2.0 * self.strength * np.abs(v)


@dataclass(frozen=True)
class CoulombFriction(HumanEffect):
    name: ClassVar[str] = "coulomb_friction"
    units: ClassVar[str] = "N"
    allowed: ClassVar[tuple[float, float]] = (0.0, 30.0)
    typical: ClassVar[float] = 2.0
    regularisation_velocity_m_per_s: ClassVar[float] = 0.005

    def t8_force(self, displacement_m, velocity_m_per_s, context):
        x = velocity_m_per_s / self.regularisation_velocity_m_per_s
        tanh = np.tanh(x)
        d_dv = self.strength * (1.0 - tanh * tanh) / self.regularisation_velocity_m_per_s
        return self.strength * tanh, np.zeros_like(x), d_dv
