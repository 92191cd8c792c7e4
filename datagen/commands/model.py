"""``trunklab model info human|elephant [...] --json``: the model's counts as JSON."""

from __future__ import annotations

from trunklab.datagen.families import family_names

import json


def register(subparsers) -> None:
    model = subparsers.add_parser("model", help="inspect a model")
    actions = model.add_subparsers(dest="action", metavar="ACTION", required=True)
    info = actions.add_parser("info", help="counts, mass and first modes of a model")
    info.add_argument("model", choices=family_names())
    info.add_argument("--subject", choices=("P1", "P2"), help="human: a calibrated subject")
    info.add_argument("--age-y", type=float)
    info.add_argument("--mass-kg", type=float)
    info.add_argument("--height-cm", type=float)
    info.add_argument("--sex", choices=("male", "female"), default="male")
    info.add_argument("--json", action="store_true", help="print JSON (the default output)")
    info.set_defaults(func=_info)


def _info(args) -> int:
    from trunklab.datagen.families import family

    model_family = family(args.model)
    payload = model_family.resolve("info")(**{k: getattr(args, k) for k in model_family.info_options})
    print(json.dumps(payload, indent=2))
    return 0
