"""Physical linear elements at T8 that a linear baseline may be missing: a relaxation, a reflex.

Contract: :class:`WithLinearElement(base, element)` is a baseline structure
(names, bounds, steps, ``rows(x)``, and ``terms(x)``, the element's force at T8 for the
compiled modal Newmark, :mod:`trunklab.datagen.human.nonlinear_kernel`) made of a structure
``base`` (the FE trunk or a fitted modal approximation) and one element of
:data:`ELEMENTS`, nested: strength 0 is ``base`` exactly. The element's shape parameter (the
relaxation's time constant, the reflex's latency) is fitted beside the strength, started
from each value of the element's grid.

- ``viscoelastic_relaxation``: a Maxwell branch from T8 to ground, a spring s k in series
  with a dashpot s k tau (k the static T8 stiffness): a force that follows a displacement
  step and then relaxes with time constant tau. Fingerprint: a slow creep after the push.
- ``reflex_feedback``: a delayed restoring force g k u(t - latency), the stretch reflex of
  the trunk's muscles. Fingerprint: the trunk is as compliant as without it for the first
  latency, then stiffer.

Both are linear, so they belong to the linear stage
(:mod:`trunklab.datagen.diagnosis.linear_stage`), which names one when the data call for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.human import nonlinear_kernel as kernel


@dataclass(frozen=True)
class Element:
    kind: int
    parameter_name: str
    parameter_range: tuple[float, float]
    grid: tuple[float, ...]  # shape parameters the stage starts the fit at
    strength_range: tuple[float, float] = (0.0, 5.0)


ELEMENTS = {
    "viscoelastic_relaxation": Element(kernel.RELAXATION, "time_constant_s", (0.01, 5.0),
                                       (0.05, 0.2, 0.8)),
    "reflex_feedback": Element(kernel.DELAYED_FEEDBACK, "latency_s", (0.0, 0.3),
                               (0.02, 0.05, 0.08, 0.12)),
}


@dataclass(frozen=True)
class ElementForce:
    """An element's term for the compiled path (it has no memoryless Python force)."""

    kind: int
    parameter: float

    def kernel_terms(self, strength: float) -> list[tuple[int, float, float]]:
        return [(self.kind, float(strength), float(self.parameter))]


class WithLinearElement:
    """``base`` plus one element of :data:`ELEMENTS` (module docstring)."""

    def __init__(self, base, element: str):
        self.base, self.element = base, element
        spec = ELEMENTS[element]
        self.spec = spec
        self.name = f"{base.name}+{element}"
        self.names = base.names + (element, f"{element}_{spec.parameter_name}")
        self.lower = np.concatenate([base.lower, [spec.strength_range[0], spec.parameter_range[0]]])
        self.upper = np.concatenate([base.upper, [spec.strength_range[1], spec.parameter_range[1]]])
        self.step = np.concatenate([base.step, [1e-3, 1e-4]])

    def label(self) -> str:
        base = self.base.label() if hasattr(self.base, "label") else "calibrated FE trunk"
        return f"{base} with {self.element.replace('_', ' ')}"

    def _split(self, x):
        x = np.asarray(x, float)
        p = len(self.base.names)
        return x[:p], float(x[p]), float(x[p + 1])

    def rows(self, x):
        return self.base.rows(self._split(x)[0])

    def terms(self, x) -> tuple:
        _, strength, parameter = self._split(x)
        return ((ElementForce(self.spec.kind, parameter), strength),)

    def describe(self, x) -> dict:
        base_x, strength, parameter = self._split(x)
        out = {"effect": self.element, "strength": strength, self.spec.parameter_name: parameter}
        if hasattr(self.base, "describe"):
            out["base"] = self.base.describe(base_x)
        return out

    def start(self, base_x, strength: float = 0.2, parameter: float | None = None) -> np.ndarray:
        """Parameters from ``base_x``, the element at ``strength`` and its shape parameter
        (default: the first of its grid)."""
        shape = self.spec.grid[0] if parameter is None else parameter
        return np.append(np.asarray(base_x, float), [strength, shape])
