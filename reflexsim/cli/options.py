"""Options every command shares, written once: ``--params``/``--set`` (the board),
``--json``, ``--quiet``, ``--version``, ``--plot FILE`` and ``--plot-dir DIR``; and the old
spellings of options whose meaning changed, kept as errors that say what to use instead.

Importing this module imports no numerical library: the board is loaded by
:func:`board_from_args`, inside the handler.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = [
    "SET_HELP",
    "VersionAction",
    "one_line",
    "error_block",
    "os_error_text",
    "BLOCK_MAX_LINES",
    "path_text",
    "add_board_options",
    "board_from_args",
    "add_json_option",
    "add_quiet_option",
    "add_plot_option",
    "add_plot_dir_option",
    "add_renamed_option",
    "common",
    "png",
    "wrote",
]

#: Help text of every command's ``--set`` option.
SET_HELP = ("override one parameter (repeatable), e.g. comparator.pot_ratio=0.66 or "
            "timer555.c_timing_f=2.2u; engineering notation allowed; see `reflexsim params`")


def one_line(text: str) -> str:
    """``text`` with line breaks and other unprintable characters shown as escapes (a path
    or an argument may hold them)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


#: Lines of a tool's diagnostics an error block shows (the rest are counted, not printed).
BLOCK_MAX_LINES = 40


def error_block(message: str, max_lines: int = BLOCK_MAX_LINES) -> str:
    """``reflexsim: error: FIRST LINE`` and the rest of ``message`` (a compiler's diagnostics)
    indented below it, each line printable, at most ``max_lines`` of them."""
    first, *rest = message.strip().splitlines() or [""]
    out = [f"reflexsim: error: {one_line(first)}"]
    out += ["  | " + one_line(line.expandtabs(4)) for line in rest[:max_lines]]
    if len(rest) > max_lines:
        out.append(f"  | ... {len(rest) - max_lines} more lines")
    return "\n".join(out)


def os_error_text(exc: OSError) -> str:
    """One line for an :class:`OSError`: the file, then what the system said."""
    what = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename is not None:
        return f"{exc.filename}: {what}"
    return what


def path_text(text: str) -> str:
    """``argparse`` ``type=`` of a path option: any text but the empty string (which
    would otherwise mean "not given" or the current folder)."""
    if text == "":
        raise argparse.ArgumentTypeError("needs a path, got an empty string")
    return text


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("reflexsim")
    except PackageNotFoundError:  # a checkout on PYTHONPATH that was never installed
        return "(not installed)"


class VersionAction(argparse.Action):
    """``--version``: print ``reflexsim VERSION`` (from the installed metadata, looked up only
    when asked) and exit 0."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print the version and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"reflexsim {_version()}")
        parser.exit()


def add_board_options(p: argparse.ArgumentParser,
                      params_help: str = "board parameters (TOML)") -> None:
    """``--params FILE`` and the repeatable ``--set PART.FIELD=VALUE``."""
    p.add_argument("--params", metavar="FILE", type=path_text, help=params_help)
    p.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)


def board_from_args(args: argparse.Namespace) -> Any:
    """The :class:`~reflexsim.params.BoardParams` of ``--params`` (or the defaults) with
    every ``--set`` applied.

    Raises
    ------
    ParameterError
        A bad file, key or value (named, with its unit and range).
    """
    from ..params import BoardParams, apply_sets, load_toml

    base = load_toml(args.params) if getattr(args, "params", None) else BoardParams()
    return apply_sets(base, getattr(args, "set", None))


def add_json_option(p: argparse.ArgumentParser, help: str = "print the result as JSON"
                    ) -> None:
    """``--json``: the result as JSON on standard output (alone)."""
    p.add_argument("--json", action="store_true", help=help)


def add_quiet_option(p: argparse.ArgumentParser, *aliases: str) -> None:
    """``--quiet`` (and ``aliases``): no progress bar (results and errors still print)."""
    p.add_argument(*aliases, "--quiet", "-q", action="store_true",
                   help="no progress bar on stderr")


def add_plot_option(p: argparse.ArgumentParser, help: str, *aliases: str) -> None:
    """``--plot FILE`` (and ``aliases``): the command's one figure, PNG (``.png`` added to a
    name without a suffix)."""
    p.add_argument("--plot", *aliases, dest="plot", metavar="FILE.png", type=path_text,
                   help=help)


def add_plot_dir_option(p: argparse.ArgumentParser, help: str) -> None:
    """``--plot-dir DIR``: the command's several figures, one PNG each (DIR made)."""
    p.add_argument("--plot-dir", metavar="DIR", type=path_text, help=help)


class _Renamed(argparse.Action):
    """An old option spelling whose meaning changed: refused, saying what to use."""

    def __init__(self, option_strings, dest, instead: str = "", **kwargs):
        self.instead = instead
        super().__init__(option_strings, dest=argparse.SUPPRESS, nargs=1,
                         help=argparse.SUPPRESS)

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string} {values[0]}: {self.instead}")


def add_renamed_option(p: argparse.ArgumentParser, old: str, instead: str) -> None:
    """Refuse ``old`` with one line: ``instead`` says what to write now (hidden from help)."""
    p.add_argument(old, action=_Renamed, instead=instead)


def common(p: argparse.ArgumentParser, *, board: bool = True, json: str | None = None,
           quiet: tuple[str, ...] | None = None,
           params_help: str = "board parameters (TOML)") -> argparse.ArgumentParser:
    """The shared options of one command: ``--version`` always; ``--params``/``--set`` if
    ``board``; ``--json`` with help ``json`` if given; ``--quiet`` (with ``quiet`` aliases) if
    given. Returns ``p``."""
    p.add_argument("--version", action=VersionAction)
    if board:
        add_board_options(p, params_help)
    if json is not None:
        add_json_option(p, json)
    if quiet is not None:
        add_quiet_option(p, *quiet)
    return p


def png(path: str | Path) -> Path:
    """``path`` with ``.png`` added when it has no suffix (what matplotlib would write); a
    folder stays as it is, for :func:`~reflexsim.cli.checks.check_writable` to refuse (not
    ``DIR.png`` beside it)."""
    p = Path(path)
    return p if p.suffix or p.is_dir() else p.with_suffix(".png")


def wrote(path: str | Path) -> None:
    """Say on standard error that ``path`` was written."""
    print(f"wrote {path}", file=sys.stderr)
