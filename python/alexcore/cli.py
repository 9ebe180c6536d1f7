"""The ``alexcore`` command. Each subcommand is a module of alexcore.commands
with ``add_parser(subparsers)``, which registers it and sets ``func``."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import commands
from ._version import __version__
from .interrupts import Terminated, signals_as_exceptions


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="alexcore",
        description="Flight mechanics of parafoil-load systems: simulate, fit, diagnose.")
    parser.add_argument("--version", action="version", version=f"alexcore {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        importlib.import_module(f"{commands.__name__}.{info.name}").add_parser(sub)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        with signals_as_exceptions():
            return int(args.func(args) or 0)
    except (ValueError, RuntimeError, OSError) as e:
        print(f"alexcore {args.command}: error: {e}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Terminated) as e:   # the shell's 128 + signal number
        word, status = ("terminated", 143) if isinstance(e, Terminated) else ("interrupted", 130)
        print(f"alexcore {args.command}: {word}", file=sys.stderr)
        return status


if __name__ == "__main__":
    sys.exit(main())
