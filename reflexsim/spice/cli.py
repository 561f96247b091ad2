"""``reflexsim crosscheck``: behavioural models against the ngspice netlists."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..params import SET_HELP
from ..progress import add_quiet_option

__all__ = ["register", "format_table", "plot_overlays"]


def register(subparsers) -> None:
    """Add the ``crosscheck`` subcommand."""
    p = subparsers.add_parser(
        "crosscheck", help="compare the behavioural models with the ngspice netlists",
        description="Run every part netlist and the whole board in ngspice and compare them "
                    "with the behavioural models on named metrics.")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="DIR", help="write waveform overlays (PNG) per part")
    p.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    p.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    p.add_argument("--block", action="append", metavar="NAME",
                   help="only this block (repeatable): comparator, timer555, fet_inverter, "
                        "divider, hbridge, motor or board (the whole board netlist)")
    add_quiet_option(p)
    p.set_defaults(handler=_handle)


def format_table(result) -> str:
    """Fixed-width text table of the checks."""
    rows = [("block", "metric", "behavioural", "spice", "error", "tol", "unit", "")]
    for c in result.checks:
        rows.append((c.block, c.metric, f"{c.behavioural:.6g}", f"{c.spice:.6g}",
                     f"{c.error:.2e}", f"{c.tolerance:.1e}", c.unit,
                     "ok" if c.passed else "FAIL"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip()
             for r in rows]
    n_fail = sum(not c.passed for c in result.checks)
    lines.append(f"{len(result.checks) - n_fail}/{len(result.checks)} checks pass")
    return "\n".join(lines)


def plot_overlays(result, folder: str | Path) -> list[Path]:
    """One PNG per block: behavioural (solid) and ngspice (dashed) waveforms."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    by_block: dict[str, list] = {}
    for o in result.overlays:
        by_block.setdefault(o.block, []).append(o)
    paths = []
    for block, items in by_block.items():
        fig, axes = plt.subplots(len(items), 1, figsize=(8, 2.8 * len(items)), squeeze=False)
        for ax, o in zip(axes[:, 0], items, strict=True):
            ax.plot(o.t_behavioural, o.behavioural, label="behavioural", lw=1.6)
            ax.plot(o.t_spice, o.spice, "--", label="ngspice", lw=1.2)
            ax.set_ylabel(f"{o.signal} [{o.unit}]")
            ax.set_xlabel("t [s]")
            ax.legend(loc="best")
        fig.suptitle(f"crosscheck: {block}")
        fig.tight_layout()
        path = folder / f"crosscheck_{block}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _handle(args) -> int:
    from ..cli import UserError
    from ..cli_checks import check_writable_dir
    from ..params import BoardParams, apply_sets, load_toml
    from ..progress import progress
    from .crosscheck import PART_CHECKS, CrosscheckResult, run_crosscheck
    from .runner import SpiceError

    board = apply_sets(load_toml(args.params) if args.params else BoardParams(), args.set)
    checks: list = []
    overlays: list = []
    names = [*PART_CHECKS, "board"]
    unknown = sorted(set(args.block or ()) - set(names))
    if unknown:
        raise UserError(f"--block {unknown[0]}: unknown block; allowed: {', '.join(names)}")
    names = [n for n in names if not args.block or n in args.block]
    if args.plot:
        check_writable_dir(args.plot, "--plot")
    try:
        with progress(len(names), "crosscheck", "block", quiet=args.quiet) as bar:
            for name in names:  # one block at a time, for the progress bar
                bar.set_postfix_str(name)
                part = run_crosscheck(board, blocks=(name,))
                checks += part.checks
                overlays += part.overlays
                bar.update(1)
    except SpiceError as exc:
        raise UserError(str(exc)) from None
    result = CrosscheckResult(tuple(checks), tuple(overlays))
    if args.plot:
        for p in plot_overlays(result, args.plot):
            print(f"wrote {p}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_table(result))
    return 0 if result.all_pass else 1
