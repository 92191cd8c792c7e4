"""``trunklab elephant reproduce [--trials N] [--seed S] [--noise-m X] --json OUT``.

Runs the seed-001 pipeline on synthetic reaching trials (trials -> force estimation ->
stereotypical laws -> forward reproduction) and writes the result as JSON; see
:mod:`trunklab.datagen.elephant.reproduce` for the keys. ``trunklab elephant figure OUT.png``
draws the rod topology.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from trunklab.datagen.atomic_output import check_output_file, write_text_atomic
from trunklab.datagen.errors import InputError


def register(subparsers) -> None:
    elephant = subparsers.add_parser("elephant", help="the elephant-trunk rod model (seed 001)")
    actions = elephant.add_subparsers(dest="action", metavar="ACTION", required=True)
    rep = actions.add_parser("reproduce", help="the paper's pipeline on synthetic trials")
    rep.add_argument("--trials", type=int, default=12, help="number of trials (default 12: 4 B, 8 BE)")
    rep.add_argument("--seed", type=int, default=0)
    rep.add_argument("--noise-m", type=float, default=0.0, help="marker noise on node positions, m")
    rep.add_argument("--hidden", default="none", help="an elephant effect NAME=STRENGTH in the trunk")
    rep.add_argument("--json", required=True, metavar="OUT", help="where to write the result")
    rep.add_argument("--quiet", action="store_true", help="no progress bars")
    rep.set_defaults(func=_reproduce)
    fig = actions.add_parser("figure", help="draw the rod topology")
    fig.add_argument("out", help="PNG path")
    fig.set_defaults(func=_figure)


def _reproduce(args) -> int:
    if args.trials < 2 or args.trials > 200:
        raise InputError(f"--trials must be between 2 and 200, got {args.trials}")
    if not (math.isfinite(args.noise_m) and 0 <= args.noise_m <= 0.05):
        raise InputError(f"--noise-m must be in [0, 0.05] m, got {args.noise_m}")
    from trunklab.datagen.effects.base import parse_effect_spec

    if not 0 <= args.seed < 2**63:
        raise InputError(f"--seed: expected an integer in [0, 2**63 - 1], got {args.seed}")
    effect = parse_effect_spec(args.hidden, model="elephant")
    out = Path(args.json)
    if str(out.parent) and not out.parent.exists():
        raise InputError(f"--json: folder {out.parent} does not exist")
    check_output_file(out, "--json")
    from trunklab.datagen.elephant.reproduce import reproduce

    result = reproduce(args.trials, args.seed, noise_m=args.noise_m,
                       effects=() if effect is None else (effect,), progress=not args.quiet)
    write_text_atomic(out, json.dumps(result, indent=2))
    err = result["errors"]
    print(f"force_rel_error {result['force_estimation']['force_rel_error']:.4f}  "
          f"tip_rmae_B {err['tip_rmae_B']}  tip_rmae_BE {err['tip_rmae_BE']}  -> {out}")
    return 0


def _figure(args) -> int:
    from trunklab.datagen.elephant.figure import draw_topology

    check_output_file(args.out, "OUT")
    draw_topology(args.out)
    print(args.out)
    return 0
