"""``reflexsim`` command line.

Each subcommand lives beside the code it drives and exposes ``register(subparsers)``; the
handler it installs returns an exit code. Errors a user can fix (bad parameters, a missing
tool) print one line and exit non-zero, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .validation import ParameterError

__all__ = ["main", "UserError", "COMMAND_MODULES"]

#: Modules that contribute subcommands, in help order.
COMMAND_MODULES = (
    "reflexsim.race_cli",
    "reflexsim.spice.cli",
    "reflexsim.mcu.cli",
    "reflexsim.tune_cli",
    "reflexsim.learn.cli",
    "reflexsim.serve_cli",
    "reflexsim.params_cli",
)


class UserError(Exception):
    """An error the user can fix; printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block); subcommand parsers inherit it."""

    def error(self, message: str):  # type: ignore[override]
        print(f"{self.prog}: error: {_one_line(message)} (see --help)", file=sys.stderr)
        sys.exit(2)


def _one_line(text: str) -> str:
    """``text`` with line breaks and other unprintable characters shown as escapes (a path
    or an argument may hold them)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("reflexsim")
    except PackageNotFoundError:  # running from a checkout that was never installed
        from . import __version__

        return __version__


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = _Parser(
        prog="reflexsim",
        description="Simulate a robot gripper's reflex arc and race it against its firmware.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``reflexsim`` console script."""
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    for a in argv:  # argparse turns `--opt=--` into an empty list instead of refusing it
        if a.startswith("--") and a.endswith("=--"):
            parser.error(f"argument {a[:-3]}: expected a value, got '--'")
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except (ParameterError, UserError) as exc:
        print(f"reflexsim: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
