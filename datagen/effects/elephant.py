"""Elephant-trunk effects: one physical mechanism each, entering the rod dynamics.

Contract: each effect is a frozen dataclass subclass of :class:`ElephantEffect` with a
plain-number ``strength``. The rod model (:class:`trunklab.datagen.elephant.trunk.ElephantTrunk`)
reads two hooks: :meth:`modulus_factor` multiplies each rod's Young's modulus, and
:meth:`retardation_time_s` adds Kelvin-Voigt retardation time to every rod. At strength 0
the factor is exactly 1 and the added time exactly 0, so the baseline is reproduced bit for
bit; both hooks are linear in strength, so the response is continuous in it.

A third, general hook, :meth:`ElephantEffect.node_forces`, takes node positions and velocities
and returns extra forces on the nodes (N), for a mechanism the rod hooks cannot express (a
sheath, a drag, a contact). It is evaluated in Python outside the compiled rod kernel, so a
trunk with such an effect steps more slowly; it must return zero at strength 0, and the start
posture is the static equilibrium without it (a force that is not zero at rest moves the
trunk from there). See :mod:`trunklab.datagen.elephant.node_forces`.

* ``stiffness_gradient`` (dimensionless): E(s) = E_base (1 - strength * s / length) along the
  arc length s of the rod's midpoint, so E at the tip is (1 - strength) E at the base. The
  paper's model selection (Table S1) found a base-to-tip decreasing modulus fits better.
* ``tissue_viscosity`` (seconds): extra retardation time tau of Kelvin-Voigt tissue, each
  rod's damping coefficient grows by tau * E A / L0. A mode of angular frequency omega gains
  the damping ratio omega * tau / 2.
* ``hydrostatic_pressure`` (dimensionless): the segments' enclosed tissue gets the bulk
  modulus kappa = strength * 1e6 Pa (in units of the paper's apparent E), so each segment
  resists volume change with the pressure -kappa (V - V0) / V0 (the muscular hydrostat's
  incompressibility, absent from the paper's rod model; see
  :mod:`trunklab.datagen.elephant.hydrostatics`).
* ``anisotropic_stiffness`` (dimensionless): radial muscles and transverse connective tissue
  (ring and face-diagonal rods) get E (1 - strength) while longitudinal muscles and the axial
  core keep E. The paper notes its single apparent modulus ignores that the trunk's
  stiffness differs between longitudinal and radial directions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.datagen.effects.base import Effect


@dataclass(frozen=True)
class ElephantEffect(Effect):
    """Base of the elephant effects: neutral hooks."""

    model: ClassVar[str] = "elephant"

    def modulus_factor(self, arc_fraction: np.ndarray, rod_family: np.ndarray,
                       rod_kind: np.ndarray) -> np.ndarray:
        """Factor (R,) on each rod's Young's modulus; ``arc_fraction`` = s / length."""
        return np.ones_like(arc_fraction, dtype=float)

    def retardation_time_s(self) -> float:
        """Kelvin-Voigt retardation time added to every rod, seconds."""
        return 0.0

    def bulk_modulus_Pa(self) -> float:
        """Hydrostatic bulk modulus added to every segment's enclosed volume, Pa."""
        return 0.0

    def node_forces(self, positions_m: np.ndarray, velocities_m_s: np.ndarray, context) -> np.ndarray:
        """Extra forces on the nodes, N, shaped like ``positions_m`` (N, 3, B): B batch
        members that share this effect. ``context`` is a
        :class:`~trunklab.datagen.elephant.node_forces.NodeForceContext`. Forces on the clamped
        base nodes are ignored. Only called when a subclass overrides it."""
        raise NotImplementedError

    @property
    def has_node_forces(self) -> bool:
        return type(self).node_forces is not ElephantEffect.node_forces


@dataclass(frozen=True)
class StiffnessGradient(ElephantEffect):
    """Linear softening of E from base to tip: E_tip = (1 - strength) E_base."""

    name: ClassVar[str] = "stiffness_gradient"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 0.95)  # E must stay > 0 at the tip
    typical: ClassVar[float] = 0.2

    def modulus_factor(self, arc_fraction, rod_family, rod_kind):
        return 1.0 - self.strength * np.asarray(arc_fraction, dtype=float)


@dataclass(frozen=True)
class TissueViscosity(ElephantEffect):
    """Kelvin-Voigt viscosity of all rods; strength is a retardation time in seconds."""

    name: ClassVar[str] = "tissue_viscosity"
    units: ClassVar[str] = "s"
    allowed: ClassVar[tuple[float, float]] = (0.0, 0.05)
    typical: ClassVar[float] = 0.002

    def retardation_time_s(self) -> float:
        return float(self.strength)


@dataclass(frozen=True)
class AnisotropicStiffness(ElephantEffect):
    """Cross-fibre tissue softer than longitudinal: E_radial = E_transverse = (1 - s) E."""

    name: ClassVar[str] = "anisotropic_stiffness"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 0.9)
    typical: ClassVar[float] = 0.2

    def modulus_factor(self, arc_fraction, rod_family, rod_kind):
        cross = np.isin(np.asarray(rod_kind), ("radial", "ring", "diagonal"))
        return np.where(cross, 1.0 - self.strength, 1.0)


@dataclass(frozen=True)
class HydrostaticPressure(ElephantEffect):
    """Incompressible tissue: segment bulk modulus kappa = strength * 1e6 Pa."""

    name: ClassVar[str] = "hydrostatic_pressure"
    units: ClassVar[str] = "1"  # kappa in units of the apparent Young's modulus, 1e6 Pa
    allowed: ClassVar[tuple[float, float]] = (0.0, 20.0)
    typical: ClassVar[float] = 0.5
    # Not ranked by the diagnosis (``--add hydrostatic_pressure`` refits it): it has not been
    # measured on the elephant scorecard, and each bulk modulus needs its own rod batch.
    diagnosis_candidate: ClassVar[bool] = False

    def bulk_modulus_Pa(self) -> float:
        return float(self.strength) * 1.0e6
