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

State: an effect with memory (a relaxation, a delay line, a hysteresis) carries it in a
state array that the Newmark step hands it, one row per batch row, instead of keeping
anything itself. Such an effect overrides ``initial_state(strength, shape, context)`` to
return its state at rest, an array of shape ``shape + (n,)`` for a batch ``shape`` (the
default returns None: memoryless); its ``force`` then takes the state at the end of the
last step as a fifth argument (read, never written: the Newton iteration evaluates the
force several times per step), and ``advance(strength, u, v, context, state)`` returns the
state at the end of the step once its displacement u and velocity v are solved. The
context's ``dt_s`` is the step. The force's derivatives are those at that fixed state, so
the default finite differences hold for a stateful force too. Stateful effects run through
the diagnosis's batched Newmark (:mod:`trunklab.datagen.diagnosis.human_batch`, which holds
the states itself) and through ``HumanTrunk.simulate``, whose calls of :meth:`t8_force` find
the state in the Newmark run's scope (:mod:`trunklab.datagen.human.nonlinear`); outside a
run :meth:`t8_force` refuses them with an :class:`~trunklab.datagen.errors.InputError`.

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
- ``dahl_friction`` (N, stateful): Dahl's presliding friction, a hysteresis: the force
  F_d·z/z_c with the internal presliding displacement z, dz = du (1 - sign(du) z/z_c),
  z_c = 2 mm (a tenth of the strain reference u_ref: the loop is saturated over most of a
  20-30 mm push, a rate-independent counterpart of ``coulomb_friction`` whose force after a
  reversal builds up over a travel z_c instead of over a velocity v_ε). Integrated exactly
  for a motion monotonic within each step. Fingerprint: a force that lags the displacement
  after each reversal, independent of the speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.datagen.effects.base import Effect
from trunklab.datagen.errors import InputError
from trunklab.datagen.human import nonlinear_kernel as kernel


@dataclass(frozen=True)
class HumanEffectContext:
    """What an effect may read from the linear model it modifies: T8's static stiffness
    (a number, or one per batch row) and the time step (None where no stepping is meant)."""

    static_t8_stiffness_N_per_m: float
    dt_s: float | None = None


# Finite-difference steps of the default derivatives: far below the millimetres and
# centimetres per second of a step response, far above round-off of the force.
FD_DISPLACEMENT_M = 1e-7
FD_VELOCITY_M_PER_S = 1e-6


@dataclass(frozen=True)
class HumanEffect(Effect):
    model: ClassVar[str] = "human"

    def force(self, strength, displacement_m, velocity_m_per_s, context: HumanEffectContext):
        """Extra internal force at T8, N (positive resists forward motion); elementwise. A
        stateful effect's takes a fifth argument, the state (module docstring)."""
        raise NotImplementedError(f"{type(self).__name__} defines no force()")

    def initial_state(self, strength, shape: tuple[int, ...], context: HumanEffectContext):
        """The state at rest for a batch of ``shape``: an array ``shape + (n,)``, or None (the
        default) for a memoryless effect."""
        return None

    def advance(self, strength, displacement_m, velocity_m_per_s, context: HumanEffectContext, state):
        """The state at the end of a step whose T8 displacement and velocity are solved, from
        the state at its start (a new array; ``state`` is left as it was)."""
        raise NotImplementedError(f"{type(self).__name__} has a state but defines no advance()")

    @classmethod
    def is_stateful(cls) -> bool:
        """Whether the class carries a state (overrides :meth:`initial_state`)."""
        return cls.initial_state is not HumanEffect.initial_state

    def _force(self, strength, u, v, context, state):
        return self.force(strength, u, v, context) if state is None else self.force(strength, u, v, context, state)

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s,
                               context: HumanEffectContext, state=None):
        """(force, d force/d displacement, d force/d velocity); central differences of
        :meth:`force` (at the fixed ``state`` of a stateful effect) unless an effect gives
        them in closed form."""
        u, v = np.asarray(displacement_m, dtype=float), np.asarray(velocity_m_per_s, dtype=float)
        hu, hv = FD_DISPLACEMENT_M, FD_VELOCITY_M_PER_S
        # The five points in one call: an elementwise force broadcasts over a leading axis,
        # and a plug-in's cost in the Newmark step is its calls' overhead, not their size. A
        # force written for scalars, which cannot take the stack, gets the five calls.
        shape = np.broadcast_shapes(u.shape, v.shape)
        lead = (5,) + (1,) * len(shape)
        try:
            stacked = np.asarray(self._force(
                strength, u + np.array([0.0, hu, -hu, 0.0, 0.0]).reshape(lead),
                v + np.array([0.0, 0.0, 0.0, hv, -hv]).reshape(lead), context, state))
        except (TypeError, ValueError):
            stacked = None
        if stacked is not None and stacked.shape == (5,) + shape:
            return stacked[0], (stacked[1] - stacked[2]) / (2 * hu), (stacked[3] - stacked[4]) / (2 * hv)
        f = self._force(strength, u, v, context, state)
        d_du = (self._force(strength, u + hu, v, context, state)
                - self._force(strength, u - hu, v, context, state)) / (2 * hu)
        d_dv = (self._force(strength, u, v + hv, context, state)
                - self._force(strength, u, v - hv, context, state)) / (2 * hv)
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
        """What the model's dynamics call: :meth:`force_with_derivatives` at this effect's
        strength; a stateful effect's at the state the Newmark run in progress holds for it
        (:class:`trunklab.datagen.human.nonlinear.SteppingScope`), refused outside a run."""
        if not self.is_stateful():
            return self.force_with_derivatives(self.strength, displacement_m, velocity_m_per_s, context)
        from trunklab.datagen.human.nonlinear import stepping_scope

        scope = stepping_scope()
        if scope is None:
            raise InputError(f"effect {self.name!r} carries an internal state: its force exists only "
                             "inside a Newmark run, which carries the state")
        context, state = scope.state_of(self, context, np.shape(displacement_m))
        return self.force_with_derivatives(self.strength, displacement_m, velocity_m_per_s, context, state)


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


@dataclass(frozen=True)
class DahlFriction(HumanEffect):
    """Dahl's presliding friction (module docstring). The state is (w, u): the presliding
    displacement over z_c, w = z/z_c in [-1, 1], and T8's displacement at the end of the
    last step. Within a step of travel du (monotonic), dw/du = (1 - s w)/z_c (s = sign du)
    has the exact solution w = s + (w_last - s) exp(-|du|/z_c)."""

    name: ClassVar[str] = "dahl_friction"
    units: ClassVar[str] = "N"
    allowed: ClassVar[tuple[float, float]] = (0.0, 30.0)
    typical: ClassVar[float] = 2.0
    presliding_displacement_m: ClassVar[float] = 0.002
    kernel_term: ClassVar[tuple[int, float]] = (kernel.DAHL, 0.002)

    def initial_state(self, strength, shape, context):
        return np.zeros(tuple(shape) + (2,))

    def _presliding(self, displacement_m, state):
        du = displacement_m - state[..., 1]
        s = np.sign(du)
        decay = np.exp(-np.abs(du) / self.presliding_displacement_m)
        return s + (state[..., 0] - s) * decay, decay, s

    def force(self, strength, displacement_m, velocity_m_per_s, context, state):
        return strength * self._presliding(displacement_m, state)[0]

    def force_with_derivatives(self, strength, displacement_m, velocity_m_per_s, context, state=None):
        u = np.asarray(displacement_m, dtype=float)
        w, decay, s = self._presliding(u, state)
        # One-sided slopes differ at a reversal (the loop's corner); at du = 0 exactly, s = 0
        # gives their mean 1/z_c.
        d_du = strength * decay * (1.0 - s * state[..., 0]) / self.presliding_displacement_m
        return strength * w, d_du, np.zeros_like(w)

    def advance(self, strength, displacement_m, velocity_m_per_s, context, state):
        u = np.broadcast_to(np.asarray(displacement_m, dtype=float), state.shape[:-1])
        return np.stack([self._presliding(u, state)[0], u], axis=-1)
