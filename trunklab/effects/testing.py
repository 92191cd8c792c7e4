"""Check a user's own effect against the effect contract before trusting a diagnosis with it.

``check_effect(cls)`` runs the effect through its family's real dynamics and checks that
strength 0 reproduces the baseline exactly, that the response is continuous in strength and
visible at ``typical``, and that one batch row does not depend on the others; see
:mod:`trunklab.datagen.effects.contract` for the figures each check asks for.
"""

from trunklab.datagen.effects.contract import CheckOutcome, EffectCheck, EffectContractError, check_effect

__all__ = ["CheckOutcome", "EffectCheck", "EffectContractError", "check_effect"]
