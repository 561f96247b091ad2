"""``reflexsim`` command line: one module per command, shared options, one error mapping.

Each command module (:data:`COMMAND_MODULES`) exposes ``register(subparsers)``; the handler it
installs parses nothing more, calls the library and prints. Building the parser imports only
these modules and :mod:`argparse`: numpy, scipy, matplotlib and PySpice are imported by the
handler that needs them, so ``reflexsim --help`` stays fast.

Errors are mapped in one place (:func:`main`): every :class:`~reflexsim.errors.ReflexsimError`
prints one line and exits with :func:`reflexsim.errors.exit_code` (2 for input the user can
fix), never a traceback; a :class:`~reflexsim.errors.BuildError` prints its first line and
then the compiler's diagnostics as one indented block (:func:`~reflexsim.cli.options.error_block`);
an :class:`OSError` no check foresaw prints one line naming the file (exit 2).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import NoReturn

from ..errors import EXIT_USAGE, BuildError, ReflexsimError, UserError, exit_code
from .options import VersionAction, error_block, one_line, os_error_text

__all__ = ["main", "build_parser", "UserError", "COMMAND_MODULES"]

#: Modules that contribute subcommands, in help order.
COMMAND_MODULES = (
    "reflexsim.cli.race",
    "reflexsim.cli.verify",
    "reflexsim.cli.validate",
    "reflexsim.cli.firmware",
    "reflexsim.cli.tune",
    "reflexsim.cli.montecarlo",
    "reflexsim.cli.sweep",
    "reflexsim.cli.learn",
    "reflexsim.cli.heatmap",
    "reflexsim.cli.serve",
    "reflexsim.cli.params",
)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block); subcommand parsers inherit it."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {one_line(message)} (see --help)", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand (imports no numerical library)."""
    parser = _Parser(
        prog="reflexsim",
        description="Simulate a robot gripper's reflex arc and race it against its firmware.")
    parser.add_argument("--version", action=VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``reflexsim`` console script; returns the exit status."""
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    for a in argv:  # argparse turns `--opt=--` into an empty list instead of refusing it
        if a.startswith("--") and a.endswith("=--"):
            parser.error(f"argument {a[:-3]}: expected a value, got '--'")
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except BuildError as exc:  # the compiler's own words, as the block it printed
        print(error_block(str(exc)), file=sys.stderr)
        return exit_code(exc)
    except ReflexsimError as exc:
        print(f"reflexsim: error: {one_line(str(exc))}", file=sys.stderr)
        return exit_code(exc)
    except KeyboardInterrupt:
        print("reflexsim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # `reflexsim race --json | head`: the reader left; say nothing more (Python docs'
        # recipe: point stdout at devnull so the interpreter's final flush cannot fail).
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except OSError as exc:  # a file the checks could not foresee (disk full, a race on a path)
        print(f"reflexsim: error: {one_line(os_error_text(exc))}", file=sys.stderr)
        return EXIT_USAGE
