"""``reflexsim sweep``: race figures over a grid of parameter values, one CSV row each."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .checks import check_work, check_writable
from .options import add_plot_option, board_from_args, common, path_text, png, wrote

__all__ = ["register", "SWEEP_MAX_POINTS", "SWEEP_ESTIMATE_FROM", "SWEEP_MAX_SECONDS"]

#: Grid points a sweep accepts at most (each one a board built first, a race and a CSV row).
SWEEP_MAX_POINTS = 1_000_000
#: Sweeps from this many points on are timed first (one race) and the estimate printed.
SWEEP_ESTIMATE_FROM = 1000
#: Longest sweep started without asking (s): beyond it, refused unless confirmed on a terminal.
SWEEP_MAX_SECONDS = 3600.0


def _plot_file(text: str) -> Path:
    """``--plot FILE`` (``.png`` added without a suffix); a folder (what ``--plot DIR`` meant
    before it named the file) is refused with what to write instead."""
    from ..errors import UserError

    if Path(text).is_dir() or text.endswith(("/", "\\")):
        raise UserError(f"--plot {text}: is a directory; --plot takes the figure's file "
                        f"name now (e.g. --plot {Path(text) / 'sweep.png'})")
    return png(text)


def _sweep(args: argparse.Namespace) -> int:
    import csv

    from tqdm import tqdm

    from ..errors import UserError
    from ..sweep import COLUMNS, RULES, build_grid, csv_cells, parse_axis, runnable_rows
    from ..workload import SWEEP_ROW_BYTES, estimate_sweep_seconds, memory_limit_bytes
    from .progress import progress

    axes = [parse_axis(a) for a in args.axes]
    names = [a.name for a in axes]
    twice = next((n for i, n in enumerate(names) if n in names[:i]), None)
    if twice is not None:
        raise UserError(f"sweep: {twice} is given as two axes; give each field one "
                        "START:STOP:N")
    base = board_from_args(args)
    if args.csv:
        check_writable(args.csv, "--csv")
    if args.plot:
        check_writable(_plot_file(args.plot), "--plot")
    points = math.prod(len(a.values) for a in axes)
    if points > SWEEP_MAX_POINTS:
        raise UserError(f"sweep: {points} grid points, more than {SWEEP_MAX_POINTS}; make "
                        "the axes shorter")
    if points >= SWEEP_ESTIMATE_FROM:
        secs = estimate_sweep_seconds(base, axes, points)
        check_work(f"sweep of {points} points", secs, points * SWEEP_ROW_BYTES,
                   max_seconds=SWEEP_MAX_SECONDS, max_bytes=memory_limit_bytes())
        print(f"reflexsim: sweep of {points} points: estimated {secs:.3g} s", file=sys.stderr)
    grid = build_grid(base, axes)
    out = open(args.csv, "w", newline="", encoding="utf-8") if args.csv else sys.stdout
    done: list[tuple[tuple[float, ...], dict]] = []
    bar = progress(len(grid), "sweep", "point", quiet=args.quiet)
    try:
        w = csv.writer(out)
        w.writerow([a.name for a in axes] + list(COLUMNS))
        for combo, row in runnable_rows(grid):
            done.append((combo, row))
            w.writerow(csv_cells(combo, row))
            out.flush()
            bar.update(1)
            where = ", ".join(f"{a.name}={v:g}" for a, v in zip(axes, combo, strict=True))
            if row["note"]:
                tqdm.write(f"reflexsim: note: {where}: {row['note']}", file=sys.stderr)
            for rule, text in RULES.items():
                if row[rule]:
                    tqdm.write(f"reflexsim: warning: {where}: {text}", file=sys.stderr)
    finally:
        bar.close()
        if out is not sys.stdout:
            out.close()
    if args.csv:
        print(f"wrote {args.csv}", file=sys.stderr)
    if args.plot:
        from ..sweep import plot_sweep

        wrote(plot_sweep(axes, done, _plot_file(args.plot)))
    return 0


def register(sub) -> None:
    """Add the ``sweep`` subcommand."""
    w = sub.add_parser("sweep", help="race figures over a grid of parameter values (CSV)",
                       description="Run the behavioural race over every combination of the "
                                   "given axes FIELD=START:STOP:N and write one CSV row each, "
                                   "with design-rule warnings (555 pulse shorter than the "
                                   "release, overdrive current and heating limits).")
    w.add_argument("axes", nargs="+", metavar="FIELD=START:STOP:N",
                   help="e.g. comparator.pot_ratio=0.5:0.8:7")
    common(w, quiet=())
    w.add_argument("--csv", metavar="FILE", type=path_text, help="output CSV (default: stdout)")
    add_plot_option(w, "draw trip temperature, release latency and motion speed-up against "
                       "the first axis into FILE.png (an existing folder is refused: "
                       "--plot DIR/sweep.png is what --plot DIR wrote before)")
    w.set_defaults(handler=_sweep)
