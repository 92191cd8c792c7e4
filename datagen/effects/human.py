"""Human-trunk effects: nonlinear forces that act at T8 inside the modal Newmark dynamics.

Contract: each effect is a frozen :class:`~trunklab.datagen.effects.base.Effect` with model "human"
and a method ``force(strength, displacement_m, velocity_m_per_s, context)`` returning the
extra internal force at T8 (N, positive resisting forward motion). The strength is passed
explicitly (an array, one value per row, when the diagnosis batches candidates), so the
hook is elementwise in all of its array arguments and must give 0 at strength 0.
``force_with_derivatives`` adds the partial derivatives with respect to T8's anterior
displacement and velocity; its default takes central finite differences of ``force``, and
the shipped effects give theirs in closed form. The force is applied at T8 against the
external push and projected on the modes; each Newmark step solves it with a scalar Newton
iteration (``trunklab.datagen.human.nonlinear``). At strength 0 the trunk takes the linear
filter path, so the baseline is reproduced exactly.

Strength scales, chosen so that a ``typical`` strength changes a 90–120 N step response
(T8 overshoot 18–30 mm, peak speed about 0.2 m/s) by a few to tens of percent:

- ``stiffness_softening`` (dimensionless): the restoring force at T8 loses the fraction
  s·u²/(u_ref² + u²) of the linear static stiffness, u_ref = 20 mm. Cubic (s·k·u³/u_ref²) at
  small amplitude, bounded at large amplitude (tangent stiffness stays positive for s < 0.88).
  Fingerprint: frequency falls and the response per newton rises with amplitude.
- ``strain_stiffening`` (dimensionless): the J-shaped stress-strain curve of soft tissue,
  a restoring force s·k·u³/u_ref² added to the linear one (u_ref = 20 mm: the trunk is
  (1 + 3s) times as stiff, tangentially, at 20 mm). Fingerprint: frequency rises and the
  response per newton falls with amplitude.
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

from trunklab.datagen.effects.base import Effect
from trunklab.datagen.human import nonlinear_kernel as kernel


@dataclass(frozen=True)
class HumanEffectContext:
    """What an effect may read from the linear model it modifies."""

    static_t8_stiffness_N_per_m: float


# Finite-difference steps of the default derivatives: far below the millimetres and
# centimetres per second of a step response, far above round-off of the force.
FD_DISPLACEMENT_M = 1e-7
FD_VELOCITY_M_PER_S = 1e-6


@dataclass(frozen=True)
class HumanEffect(Effect):
    model: ClassVar[str] = "human"

    def force(self, strength, displacement_m, velocity_m_per_s, context: HumanEffectContext):
        """Extra internal force at T8, N (positive resists forward motion); elementwise."""
        raise NotImplementedError(f"{type(self).__name__} defines no force()")

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s,
                               context: HumanEffectContext):
        """(force, d force/d displacement, d force/d velocity); central differences of
        :meth:`force` unless an effect gives them in closed form."""
        u, v = np.asarray(displacement_m, dtype=float), np.asarray(velocity_m_per_s, dtype=float)
        hu, hv = FD_DISPLACEMENT_M, FD_VELOCITY_M_PER_S
        # The five points in one call: an elementwise force broadcasts over a leading axis,
        # and a plug-in's cost in the Newmark step is its calls' overhead, not their size. A
        # force written for scalars, which cannot take the stack, gets the five calls.
        shape = np.broadcast_shapes(u.shape, v.shape)
        lead = (5,) + (1,) * len(shape)
        try:
            stacked = np.asarray(self.force(
                strength, u + np.array([0.0, hu, -hu, 0.0, 0.0]).reshape(lead),
                v + np.array([0.0, 0.0, 0.0, hv, -hv]).reshape(lead), context))
        except (TypeError, ValueError):
            stacked = None
        if stacked is not None and stacked.shape == (5,) + shape:
            return stacked[0], (stacked[1] - stacked[2]) / (2 * hu), (stacked[3] - stacked[4]) / (2 * hv)
        f = self.force(strength, u, v, context)
        d_du = (self.force(strength, u + hu, v, context) - self.force(strength, u - hu, v, context)) / (2 * hu)
        d_dv = (self.force(strength, u, v + hv, context) - self.force(strength, u, v - hv, context)) / (2 * hv)
        return f, d_du, d_dv

    @classmethod
    def kernel_terms(cls, strength: float) -> list[tuple[int, float, float]] | None:
        """(code, strength, shape parameter) of each closed-form term the compiled Newmark
        evaluates (:mod:`trunklab.datagen.human.nonlinear_kernel`), or None: the Python path.
        Only a class that sets ``kernel_term`` itself has one, so a subclass that changes
        the force cannot inherit a wrong one."""
        term = cls.__dict__.get("kernel_term")
        return None if term is None else [(term[0], float(strength), term[1])]

    def t8_force(self, displacement_m, velocity_m_per_s, context: HumanEffectContext):
        """What the dynamics call: :meth:`force_with_derivatives` at this effect's strength."""
        return self.force_with_derivatives(self.strength, displacement_m, velocity_m_per_s, context)


@dataclass(frozen=True)
class StiffnessSoftening(HumanEffect):
    name: ClassVar[str] = "stiffness_softening"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 0.8)
    typical: ClassVar[float] = 0.1
    reference_displacement_m: ClassVar[float] = 0.020
    kernel_term: ClassVar[tuple[int, float]] = (kernel.SOFTENING, 0.020)

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        u = displacement_m
        return -strength * context.static_t8_stiffness_N_per_m * u**3 / (self.reference_displacement_m**2 + u * u)

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s, context):
        u = displacement_m
        k = context.static_t8_stiffness_N_per_m
        ref2 = self.reference_displacement_m**2
        denom = ref2 + u * u
        force = -strength * k * u**3 / denom
        d_du = -strength * k * u * u * (3.0 * ref2 + u * u) / denom**2
        return force, d_du, np.zeros_like(u)


@dataclass(frozen=True)
class StrainStiffening(HumanEffect):
    name: ClassVar[str] = "strain_stiffening"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 5.0)
    typical: ClassVar[float] = 0.1
    reference_displacement_m: ClassVar[float] = 0.020
    kernel_term: ClassVar[tuple[int, float]] = (kernel.STIFFENING, 0.020)

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        u = displacement_m
        return strength * context.static_t8_stiffness_N_per_m * u**3 / self.reference_displacement_m**2

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s, context):
        u = displacement_m
        k_ref = strength * context.static_t8_stiffness_N_per_m / self.reference_displacement_m**2
        return k_ref * u**3, 3.0 * k_ref * u * u, np.zeros_like(u)


@dataclass(frozen=True)
class QuadraticDamping(HumanEffect):
    name: ClassVar[str] = "quadratic_damping"
    units: ClassVar[str] = "N*s^2/m^2"
    allowed: ClassVar[tuple[float, float]] = (0.0, 5000.0)
    typical: ClassVar[float] = 150.0
    kernel_term: ClassVar[tuple[int, float]] = (kernel.QUADRATIC_DAMPING, 0.0)

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        return strength * velocity_m_per_s * np.abs(velocity_m_per_s)

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s, context):
        v = velocity_m_per_s
        return strength * v * np.abs(v), np.zeros_like(v), 2.0 * strength * np.abs(v)


@dataclass(frozen=True)
class CoulombFriction(HumanEffect):
    name: ClassVar[str] = "coulomb_friction"
    units: ClassVar[str] = "N"
    allowed: ClassVar[tuple[float, float]] = (0.0, 30.0)
    typical: ClassVar[float] = 2.0
    regularisation_velocity_m_per_s: ClassVar[float] = 0.005
    kernel_term: ClassVar[tuple[int, float]] = (kernel.FRICTION, 0.005)

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        return strength * np.tanh(velocity_m_per_s / self.regularisation_velocity_m_per_s)

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s, context):
        x = velocity_m_per_s / self.regularisation_velocity_m_per_s
        tanh = np.tanh(x)
        d_dv = strength * (1.0 - tanh * tanh) / self.regularisation_velocity_m_per_s
        return strength * tanh, np.zeros_like(x), d_dv
