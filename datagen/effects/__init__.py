"""Named, nested physical effects (strength 0 is the baseline exactly)."""

from trunklab.datagen.effects.base import Effect, effect_names, make_effect, parse_effect_spec

__all__ = ["Effect", "effect_names", "make_effect", "parse_effect_spec"]
