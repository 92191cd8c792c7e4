"""``trunklab demo [--out DIR] [--quick] [--spawn | --connect ADDR]``: the kit end to end.

Runs the quickstart sweeps, trains small surrogates, validates both models against the
papers' data, runs a hidden-effect diagnosis, and writes DIR/report.md (with plots) and
DIR/demo.rrd. Exit 0 only when every step ran; see :mod:`trunklab.datagen.demo.pipeline`.
"""

from __future__ import annotations

from pathlib import Path

DEFAULT_OUT = Path("trunklab-demo")


def register(subparsers) -> None:
    demo = subparsers.add_parser("demo", help="run the whole kit end to end on embedded defaults")
    demo.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    demo.add_argument("--quick", action="store_true", help="smaller sweeps and training (about a minute)")
    demo.add_argument("--seed", type=int, default=0, help="seed of every random step (default 0)")
    sinks = demo.add_mutually_exclusive_group()
    sinks.add_argument("--spawn", action="store_true", help="also open the Rerun viewer")
    sinks.add_argument("--connect", metavar="ADDR", help="also stream to a running viewer (HOST:PORT or URL)")
    demo.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    demo.set_defaults(func=_demo)


def _demo(args) -> int:
    from trunklab.datagen.demo import run_demo
    from trunklab.datagen.errors import InputError

    if args.seed < 0:
        raise InputError(f"--seed: expected an integer >= 0, got {args.seed}")
    return run_demo(args.out, quick=args.quick, spawn=args.spawn, connect=args.connect,
                    seed=args.seed, progress=not args.no_progress)
