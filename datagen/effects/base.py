"""The effect contract: one named physical mechanism added to a model's dynamics.

An effect is a frozen dataclass with a single plain-number ``strength``. Strength 0 is the
baseline exactly (nested models), and the response is continuous in strength. Each effect
declares which model it applies to, the physically allowed strength interval and the sign
a real tissue would give it; the model dynamics read the effect through the family's own
hooks (see ``datagen/effects/human.py`` and ``datagen/effects/elephant.py``).

Effects are looked up with :func:`make_effect`, which is what sweep definitions,
``trunklab synth --hidden NAME=S`` and ``trunklab diagnose --add NAME`` use. Defining a
subclass with a ``name`` registers it; :mod:`trunklab.datagen.effects.plugins` imports the
modules that define a user's own effects (``--effects``, ``[plugins]``, entry points).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from trunklab.datagen.errors import InputError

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
    # Whether the diagnosis ranks this effect among its candidates (a user's effect is one).
    diagnosis_candidate: ClassVar[bool] = True

    def __init_subclass__(cls, register: bool = True, **kwargs):
        # ``class E(HumanEffect, register=False)`` keeps a class out of the registry (a test's
        # deliberately broken effect must not become anyone's candidate).
        super().__init_subclass__(**kwargs)
        if cls.name and register:
            known = _REGISTRY.get(cls.name)
            if known is not None and _qualname(known) != _qualname(cls):
                raise InputError(f"effect name {cls.name!r} of {_qualname(cls)} is taken by "
                                 f"{_qualname(known)}")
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


def _qualname(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def effect_names(model: str | None = None) -> list[str]:
    """Registered effect names, optionally only those of one model."""
    _load_families()
    return sorted(n for n, c in _REGISTRY.items() if model is None or c.model == model)


def diagnosis_candidates(model: str) -> tuple[str, ...]:
    """The effects the diagnosis of ``model`` ranks: every registered one of that model that
    does not opt out (``diagnosis_candidate = False``), a user's loaded plug-ins included."""
    _load_families()
    return tuple(n for n in effect_names(model) if _REGISTRY[n].diagnosis_candidate)


def effect_class(spec, model: str | None = None) -> type[Effect]:
    """The effect class named by ``spec``: a registered name, an :class:`Effect` subclass, or
    ``"package.module:Class"`` (that module is imported, which registers the class)."""
    _load_families()
    if isinstance(spec, type):
        if not issubclass(spec, Effect) or not spec.name:
            raise InputError(f"{spec!r} is not a named trunklab effect class")
        cls = spec
    elif isinstance(spec, str) and ":" in spec:
        from trunklab.datagen.effects.plugins import load_object

        cls = load_object(spec)
        if not (isinstance(cls, type) and issubclass(cls, Effect) and cls.name):
            raise InputError(f"{spec!r} is not a named trunklab effect class")
    else:
        cls = _REGISTRY.get(str(spec))
        if cls is None:
            known = ", ".join(effect_names(model))
            raise InputError(f"unknown effect {spec!r}; known effects: {known}")
    if model is not None and cls.model != model:
        raise InputError(f"effect {cls.name!r} is a {cls.model or 'model-less'} effect, "
                         f"not a {model} one; known {model} effects: {', '.join(effect_names(model))}")
    return cls


def make_effect(spec, strength: float = 0.0, model: str | None = None) -> Effect:
    """The effect ``spec`` (see :func:`effect_class`) at ``strength``, validated; an
    :class:`InputError` if unknown or outside its allowed range."""
    return effect_class(spec, model=model)(strength=float(strength)).validate()


def parse_effect_spec(spec: str, model: str | None = None) -> Effect | None:
    """Parse ``NAME=STRENGTH`` (or ``none``) as given on the command line."""
    if spec.strip().lower() == "none":
        return None
    name, sep, value = spec.rpartition("=")
    if not sep:
        raise InputError(f"effect {spec!r}: expected NAME=STRENGTH or none")
    try:
        strength = float(value)
    except ValueError:
        raise InputError(f"effect {name!r}: strength {value!r} is not a number") from None
    return make_effect(name.strip(), strength, model=model)


def _load_families() -> None:
    # The families register themselves on import; importing here keeps the registry
    # complete whichever module a caller imported first. Installed distributions add
    # theirs through the ``trunklab.effects`` entry-point group.
    import importlib

    for family in ("trunklab.datagen.effects.human", "trunklab.datagen.effects.elephant"):
        importlib.import_module(family)
    from trunklab.datagen.effects.plugins import load_entry_points

    load_entry_points()
