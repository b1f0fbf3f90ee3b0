"""The ``pcopt`` command line: small command functions over library calls.

Each sub-module adds its sub-commands with ``add_parsers(subparsers)``; a command function
takes the parsed arguments and returns the exit code. Errors a user can fix
(:class:`pcopt.errors.PcoptError`) are printed as one line, never as a traceback.
"""
from __future__ import annotations

import argparse
import os
import sys

from ..errors import PcoptError

COMMAND_MODULES = ("simulate", "static", "study", "plot", "sensitivity")


def build_parser() -> argparse.ArgumentParser:
    from importlib import import_module

    parser = argparse.ArgumentParser(prog="pcopt", description="Pantograph-catenary simulation and design optimisation")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        try:
            module = import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:  # a command family not built yet
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        module.add_parsers(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except PcoptError as exc:
        print(f"pcopt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pcopt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (``pcopt show | head``): stop quietly, as the shell tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so that the exit flush cannot fail again
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
