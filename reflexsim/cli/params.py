"""``reflexsim params``: every board parameter with its value, unit, range and source."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .options import board_from_args, common, path_text

__all__ = ["register", "params_table"]


def params_table(board) -> list[dict]:
    """One record per parameter of ``board`` (:class:`~reflexsim.params.BoardParams`): name,
    value, unit, range, kind and source."""
    from ..params import iter_fields

    rows = []
    for name, value, spec in iter_fields(board):
        rows.append({"name": name, "value": value, "unit": spec.unit, "kind": spec.kind,
                     "range": spec.range_text(), "lo": spec.lo if spec.kind in ("float", "int")
                     else None, "hi": spec.hi if spec.kind in ("float", "int") else None,
                     "choices": list(spec.choices) or None, "source": spec.doc})
    return rows


def _fmt_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _params(args: argparse.Namespace) -> int:
    from ..params import dump_toml

    board = board_from_args(args)
    if args.toml not in (None, "-"):
        from .checks import check_writable

        check_writable(args.toml, "--toml")
    if args.toml is not None:
        text = dump_toml(board, comments=True)
        if args.toml == "-":
            sys.stdout.write(text)
        else:
            try:
                Path(args.toml).write_text(text, encoding="utf-8")
            except OSError as exc:  # past the checks: a file system that refuses the data
                from ..errors import UserError

                raise UserError(f"--toml {args.toml}: {exc.strerror or exc}") from None
            print(f"wrote {args.toml}", file=sys.stderr)
        return 0
    rows = params_table(board)
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        rng = r["range"]
        if r["choices"] and len(r["choices"]) > 6:
            rng = f"one of {r['choices'][0]} … {r['choices'][-1]}"
        print(f"{r['name']:{width}s}  {_fmt_value(r['value']):>12s} {r['unit']:8s} "
              f"{rng:28s} {r['source']}")
    return 0


def register(sub) -> None:
    """Add ``params`` to the ``reflexsim`` subcommands."""
    p = sub.add_parser("params", help="list every parameter: value, unit, range, source",
                       description="Every board parameter (defaults, or --params/--set "
                                   "applied) with its value, unit, allowed range and datasheet "
                                   "source; --toml writes a commented TOML that loads back "
                                   "identically.")
    common(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--toml", nargs="?", const="-", metavar="FILE", type=path_text,
                   help="write the commented TOML to FILE (default: stdout)")
    g.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(handler=_params)
