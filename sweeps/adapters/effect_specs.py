"""Effect strengths as sweep inputs: ``effect_<name>`` columns for a model's effects.

Every registered effect of the model (``trunklab.datagen.effects``) can be swept as the parameter
``effect_<name>`` within its physically allowed strength interval, or fixed in ``[effects]``.
Only the effects a definition mentions become columns.
"""

from __future__ import annotations

from trunklab.sweeps.adapters.base import ParameterSpec

PREFIX = "effect_"


def effect_specs(model: str) -> dict[str, ParameterSpec]:
    from trunklab.datagen.effects import effect_names, make_effect

    specs = {}
    for name in effect_names(model):
        effect = make_effect(name, 0.0, model=model)
        lo, hi = effect.allowed
        specs[PREFIX + name] = ParameterSpec(PREFIX + name, f"strength of {name} ({effect.units})",
                                             lo, hi, default=0.0)
    return specs


def effect_columns(definition) -> list[str]:
    names = [n for n, _ in definition.parameters if n.startswith(PREFIX)]
    return names + [PREFIX + n for n, _ in definition.effects if PREFIX + n not in names]


def effects_of(model: str, strengths, make_effect) -> tuple:
    """Effect objects for ``(column, strength)`` pairs; zero strengths are left out, which is
    the baseline exactly (strength 0 reproduces it by the effect contract)."""
    return tuple(make_effect(col[len(PREFIX):], s, model=model) for col, s in strengths if s != 0.0)
