"""CLI command families: each module exposes ``register(subparsers)``.

:func:`add_effects_option` and :func:`load_effects_option` give the commands that run a model
(``synth``, ``diagnose``, ``sweep run``) the same ``--effects MODULE_OR_FILE`` option.
"""


def add_effects_option(parser) -> None:
    parser.add_argument("--effects", action="append", default=[], metavar="MODULE_OR_FILE",
                        help="import this module or Python file first, so that the effects it "
                             "defines can be used (repeatable)")


def load_effects_option(args) -> list[str]:
    from trunklab.datagen.effects.plugins import load_plugins

    return load_plugins(getattr(args, "effects", None) or [])
