"""The hidden effects of a synthetic measurement, and how its truth file names them.

``as_effects(hidden)`` takes None, one effect or several and returns a tuple; ``truth_fields``
gives the truth file's keys: ``hidden`` ("none" or ``NAME=S[,NAME=S]``), ``hidden_effect`` and
``strength`` (the first effect's, as for a single plant) and ``hidden_effects`` (all of them).
"""

from __future__ import annotations

from trunklab.datagen.effects import Effect


def as_effects(hidden) -> tuple[Effect, ...]:
    if hidden is None:
        return ()
    return (hidden,) if isinstance(hidden, Effect) else tuple(hidden)


def truth_fields(effects: tuple[Effect, ...]) -> dict:
    return {
        "hidden": ",".join(f"{e.name}={e.strength:g}" for e in effects) or "none",
        "hidden_effect": effects[0].name if effects else None,
        "strength": effects[0].strength if effects else 0.0,
        "hidden_effects": [{"effect": e.name, "strength": e.strength} for e in effects],
    }
