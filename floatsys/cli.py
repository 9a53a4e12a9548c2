"""The ``floatsys`` command. Each sub-command lives in ``floatsys/commands/<name>.py`` and
provides ``add_parser(subparsers)`` and ``run(args) -> int``."""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

from floatsys.errors import FloatsysError
from floatsys.reporting import concise_warnings

#: sub-command name -> module under floatsys.commands
COMMANDS: dict[str, str] = {
    "run": "run",
    "hydro": "hydro",
    "fit": "fit",
    "bem": "bem",
    "fmu": "fmu",
    "ocp": "ocp",
    "sweep": "sweep",
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command whose module is present."""
    parser = argparse.ArgumentParser(
        prog="floatsys",
        description="Time-domain simulation of floating multibody systems in waves.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMANDS.values():
        try:
            mod = import_module(f"floatsys.commands.{module}")
        except ModuleNotFoundError as exc:
            if exc.name == f"floatsys.commands.{module}":
                continue
            raise
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``floatsys`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        with concise_warnings():
            return int(args._run(args) or 0)
    except FloatsysError as exc:
        print(f"floatsys {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
