"""The ``trunklab`` command line.

Each command family lives in ``datagen/commands/<family>.py`` and exposes
``register(subparsers)``, which adds its sub-command and sets ``func`` (a callable taking
the parsed namespace and returning an exit code). Registration must stay cheap: heavy
imports (torch, cvxpy, rerun, dask) happen inside ``func``.

Contract: bad input gives one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from trunklab.datagen.errors import InputError

# Order is the order shown in ``trunklab --help``.
COMMAND_FAMILIES = (
    "demo",
    "model",
    "calibrate",
    "elephant",
    "sweep",
    "surrogate",
    "synth",
    "diagnose",
    "measurements",
    "bench",
    "view",
)


class _OneLineParser(argparse.ArgumentParser):
    """argparse prints usage plus a message; we keep it to the one line users need."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="trunklab", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)
    for family in COMMAND_FAMILIES:
        try:
            module = importlib.import_module(f"trunklab.datagen.commands.{family}")
        except ModuleNotFoundError as exc:
            if exc.name == f"trunklab.datagen.commands.{family}":
                continue  # that family is not part of this build
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"trunklab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("trunklab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader left (``trunklab sweep show F | head``): what it wanted was printed.
        # Point stdout at /dev/null so the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
