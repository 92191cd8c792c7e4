"""The effect contract: one named physical mechanism added to a model's dynamics.

An effect is a frozen dataclass with a single plain-number ``strength``. Strength 0 is the
baseline exactly (nested models), and the response is continuous in strength. Each effect
declares which model it applies to, the physically allowed strength interval and the sign
a real tissue would give it; the model dynamics read the effect through the family's own
hooks (see ``datagen/effects/human.py`` and ``datagen/effects/elephant.py``).

Effects are looked up by name with :func:`make_effect`, which is what sweep definitions,
``trunklab synth --hidden NAME=S`` and ``trunklab diagnose --add NAME`` use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from datagen.errors import InputError

_REGISTRY: dict[str, type["Effect"]] = {}


@dataclass(frozen=True)
class Effect:
    """Base of every effect. Subclasses set the class variables and document the physics."""

    strength: float = 0.0

    name: ClassVar[str] = ""
    model: ClassVar[str] = ""  # "human" or "elephant"
    units: ClassVar[str] = "1"  # the unit of ``strength``
    allowed: ClassVar[tuple[float, float]] = (0.0, math.inf)  # physically allowed strengths
    # The scale of a strength that changes the response noticeably; used to size finite
    # differences and as the starting step of a refit.
    typical: ClassVar[float] = 0.1

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.name:
            _REGISTRY[cls.name] = cls

    def validate(self) -> "Effect":
        lo, hi = self.allowed
        if not math.isfinite(self.strength) or not lo <= self.strength <= hi:
            raise InputError(
                f"{self.name}: strength {self.strength!r} outside its physical range [{lo}, {hi}]"
            )
        return self

    @property
    def is_null(self) -> bool:
        return self.strength == 0.0


def effect_names(model: str | None = None) -> list[str]:
    """Registered effect names, optionally only those of one model."""
    _load_families()
    return sorted(n for n, c in _REGISTRY.items() if model is None or c.model == model)


def make_effect(name: str, strength: float = 0.0, model: str | None = None) -> Effect:
    """The effect called ``name`` at ``strength``; an :class:`InputError` if unknown."""
    _load_families()
    cls = _REGISTRY.get(name)
    if cls is None or (model is not None and cls.model != model):
        known = ", ".join(effect_names(model))
        raise InputError(f"unknown effect {name!r}; known effects: {known}")
    return cls(strength=float(strength)).validate()


def parse_effect_spec(spec: str, model: str | None = None) -> Effect | None:
    """Parse ``NAME=STRENGTH`` (or ``none``) as given on the command line."""
    if spec.strip().lower() == "none":
        return None
    name, sep, value = spec.partition("=")
    if not sep:
        raise InputError(f"effect {spec!r}: expected NAME=STRENGTH or none")
    try:
        strength = float(value)
    except ValueError:
        raise InputError(f"effect {name!r}: strength {value!r} is not a number") from None
    return make_effect(name.strip(), strength, model=model)


def _load_families() -> None:
    # The families register themselves on import; importing here keeps the registry
    # complete whichever module a caller imported first.
    import importlib

    for family in ("datagen.effects.human", "datagen.effects.elephant"):
        try:
            importlib.import_module(family)
        except ModuleNotFoundError as exc:
            if exc.name != family:
                raise
