"""Effects: named, nested physical mechanisms (strength 0 is the baseline exactly).

The public face of :mod:`trunklab.datagen.effects`. A user's own effect subclasses
:class:`HumanEffect` (write ``force``; derivatives default to finite differences) or
:class:`ElephantEffect` (write a modulus, retardation or bulk hook), sets ``name``, ``units``,
``allowed`` and ``typical``, and is loaded with ``--effects FILE`` or the ``trunklab.effects``
entry-point group; :mod:`trunklab.effects.testing` checks it against the contract.
"""

from trunklab.datagen.effects import Effect, effect_names, make_effect, parse_effect_spec
from trunklab.datagen.effects.elephant import ElephantEffect
from trunklab.datagen.effects.human import HumanEffect, HumanEffectContext
from trunklab.datagen.effects.plugins import load_plugins

__all__ = ["Effect", "ElephantEffect", "HumanEffect", "HumanEffectContext", "effect_names",
           "load_plugins", "make_effect", "parse_effect_spec"]
