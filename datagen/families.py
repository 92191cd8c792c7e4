"""Model families: everything a command needs to know about one trunk model, in one place.

Contract: :data:`FAMILIES` maps each model name (``human``, ``elephant``) to a
:class:`ModelFamily`, whose fields name, as ``"package.module:attribute"`` strings resolved on
first use (so looking a family up imports nothing heavy), the family's

- ``trunk``: the model class;
- ``effect_base``: the base class of its effects (a plug-in subclasses it);
- ``info``: ``info(**options) -> dict``, what ``trunklab model info`` prints; ``info_options``
  are the command-line options it takes;
- ``load_measurements``: ``load(path) -> (data, warnings)``, the validated measurements the
  diagnosis takes (the truth file beside them is never opened);
- ``diagnose``: ``run(data, add, progress) -> dict``, the report's content;
- ``synthesise``: ``synthesise(effect, noise, seed, **options) -> (frame, truth)``;
- ``sweep_adapter``: the class that runs the model in a sweep;
- ``surrogates``: the surrogate names trained on its databases.

The CLI, ``synth``, ``diagnose``, sweeps and surrogates look a family up with :func:`family`
instead of branching on the model's name; a new model is one more entry here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from trunklab.datagen.errors import InputError


@dataclass(frozen=True)
class ModelFamily:
    name: str
    description: str
    trunk: str
    effect_base: str
    info: str
    info_options: tuple[str, ...]
    load_measurements: str
    diagnose: str
    synthesise: str
    sweep_adapter: str
    surrogates: tuple[str, ...]

    def resolve(self, field_name: str):
        """The object a ``"module:attribute"`` field names, imported now."""
        module_name, _, attribute = getattr(self, field_name).partition(":")
        return getattr(importlib.import_module(module_name), attribute)


FAMILIES: dict[str, ModelFamily] = {
    "human": ModelFamily(
        name="human",
        description="beam FE of the human trunk (seed 000), pushed at T8",
        trunk="trunklab.datagen.human.model:HumanTrunk",
        effect_base="trunklab.datagen.effects.human:HumanEffect",
        info="trunklab.datagen.human.info:model_info",
        info_options=("subject", "age_y", "mass_kg", "height_cm", "sex"),
        load_measurements="trunklab.datagen.diagnosis.run:load_human_measurements",
        diagnose="trunklab.datagen.diagnosis.run:diagnose_human",
        synthesise="trunklab.datagen.measurements.synth_human:synthesize_human",
        sweep_adapter="trunklab.sweeps.adapters.human:HumanAdapter",
        surrogates=("human-forward", "human-inverse"),
    ),
    "elephant": ModelFamily(
        name="elephant",
        description="rod model of the elephant trunk (seed 001), reaching",
        trunk="trunklab.datagen.elephant.trunk:ElephantTrunk",
        effect_base="trunklab.datagen.effects.elephant:ElephantEffect",
        info="trunklab.datagen.elephant.info:model_info",
        info_options=(),
        load_measurements="trunklab.datagen.diagnosis.run:load_elephant_measurements",
        diagnose="trunklab.datagen.diagnosis.elephant_loop:run_elephant_loop",
        synthesise="trunklab.datagen.measurements.synth_elephant:synthesize_elephant",
        sweep_adapter="trunklab.sweeps.adapters.elephant:ElephantAdapter",
        surrogates=("elephant-forward", "elephant-inverse"),
    ),
}


def family_names() -> tuple[str, ...]:
    return tuple(FAMILIES)


def family(name: str) -> ModelFamily:
    """The family called ``name``; an :class:`InputError` naming the known ones otherwise."""
    try:
        return FAMILIES[name]
    except (KeyError, TypeError):
        raise InputError(f"model {name!r}: expected one of {', '.join(FAMILIES)}") from None
