"""``reflexsim tune`` and ``reflexsim montecarlo``: threshold settings and tolerance analysis."""

from __future__ import annotations

import argparse
import json
import sys

from .params import SET_HELP, BoardParams, apply_sets, load_toml
from .progress import add_quiet_option

__all__ = ["register"]


def _board(args: argparse.Namespace) -> BoardParams:
    base = load_toml(args.params) if getattr(args, "params", None) else BoardParams()
    return apply_sets(base, getattr(args, "set", None))


def _fmt(x, spec: str) -> str:
    return "n/a" if x is None else format(x, spec)


def _tune(args: argparse.Namespace) -> int:
    from .cli import UserError
    from .tune import tune

    if (args.trip_temp is None) == (args.pot_ratio is None):
        raise UserError("give exactly one of --trip-temp C and --pot-ratio R")
    res = tune(_board(args), trip_temp_c=args.trip_temp, pot_ratio=args.pot_ratio,
               simulate_ramp=not args.no_sim)
    if args.json:
        json.dump(res.to_dict(), sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"trip temperature     {res.trip_temp_c:.3f} °C (release {res.release_temp_c:.3f} °C)")
    print(f"potentiometer ratio  {res.pot_ratio:.5f}  (V_ref = {res.v_ref_v:.4f} V, "
          f"trips at V_div = {res.v_trip_v:.4f} V with {res.offset_v * 1e3:g} mV offset)")
    print(f"firmware threshold   brain.threshold_c = {res.trip_temp_c:.2f} °C -> ADC code "
          f"{_fmt(res.adc_threshold, 'd')} (reached at {_fmt(res.adc_threshold_temp_c, '.3f')} °C)")
    print(f"simulated ramp trip  {_fmt(res.simulated_trip_temp_c, '.3f')} °C")
    return 0


def _montecarlo(args: argparse.Namespace) -> int:
    from .montecarlo import load_spec, plot_histograms, run_montecarlo, write_csv
    from .progress import progress

    spec = load_spec(args.spec) if args.spec else None
    board = _board(args)
    with progress(args.n, "montecarlo", "variant", quiet=args.quiet) as bar:
        res = run_montecarlo(board, args.n, seed=args.seed, spec=spec, jobs=args.jobs,
                             on_chunk=bar.update)
    summary = res.summary()
    if args.csv:
        write_csv(res, args.csv)
        print(f"wrote {args.csv}", file=sys.stderr)
    if args.plot:
        for path in plot_histograms(res, args.plot):
            print(f"wrote {path}", file=sys.stderr)
    from .sweep import RULES

    for rule, count in summary["design_rules"].items():
        if count:
            print(f"reflexsim: warning: {count} of {res.n} variants: {RULES[rule]}",
                  file=sys.stderr)
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"{res.n} variants, seed {args.seed}")
    for name, st in summary["metrics"].items():
        print(f"  {name:22s} mean {st['mean']:.6g}  std {st['std']:.4g}  "
              f"p1 {st['p01']:.6g}  p99 {st['p99']:.6g}")
    print(f"  false trips            {summary['false_trips']} "
          f"({summary['false_trip_rate']:.3%})")
    print(f"  never trip / release   {summary['never_trips']} / {summary['never_releases']}")
    print(f"  yield                  {summary['yield']:.3%}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import csv

    from tqdm import tqdm

    from .progress import progress
    from .sweep import COLUMNS, RULES, build_grid, parse_axis, plot_sweep, sweep_rows

    axes = [parse_axis(a) for a in args.axes]
    grid = build_grid(_board(args), axes)
    out = open(args.csv, "w", newline="", encoding="utf-8") if args.csv else sys.stdout
    done: list[tuple[tuple[float, ...], dict]] = []
    bar = progress(len(grid), "sweep", "point", quiet=args.quiet)
    try:
        w = csv.writer(out)
        w.writerow([a.name for a in axes] + list(COLUMNS))
        for combo, row in sweep_rows(grid):
            done.append((combo, row))
            cells = []
            for col in COLUMNS:
                v = row[col]
                cells.append("" if v is None else str(v).lower() if isinstance(v, bool)
                             else repr(float(v)) if isinstance(v, float) else str(v))
            w.writerow([repr(float(x)) for x in combo] + cells)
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
        from pathlib import Path

        print(f"wrote {plot_sweep(axes, done, Path(args.plot) / 'sweep.png')}", file=sys.stderr)
    return 0


def register(sub) -> None:
    """Add the ``tune``, ``montecarlo`` and ``sweep`` subcommands."""
    p = sub.add_parser("tune", help="potentiometer and firmware threshold for a trip temperature",
                       description="Closed-form potentiometer setting for a reflex trip "
                                   "temperature (or the inverse), confirmed on a simulated "
                                   "slow heating ramp.")
    p.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    p.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--trip-temp", type=float, metavar="C", help="wanted trip temperature (°C)")
    g.add_argument("--pot-ratio", type=float, metavar="R",
                   help="wiper ratio (0..1) whose trip temperature is wanted")
    p.add_argument("--no-sim", action="store_true", help="skip the confirming simulation")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(handler=_tune)

    m = sub.add_parser("montecarlo", help="component-tolerance Monte Carlo (vectorised)",
                       description="Trip temperature, 555 pulse width, release time, "
                                   "overdrive stress and false trips over sampled component "
                                   "tolerances, with the yield against a spec; same seed, "
                                   "same numbers.")
    m.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    m.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    add_quiet_option(m)
    m.add_argument("--spec", metavar="FILE", help="tolerances and yield spec (TOML)")
    m.add_argument("--n", type=int, default=10_000, help="number of variants (default 10000)")
    m.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    m.add_argument("--jobs", type=int, nargs="?", default=1, const=0, metavar="N",
                   help="worker processes (default 1; --jobs alone or 0: every core)")
    m.add_argument("--json", action="store_true", help="print the summary as JSON")
    m.add_argument("--csv", metavar="FILE", help="write every variant to CSV")
    m.add_argument("--plot", metavar="DIR", help="write histograms (PNG) into DIR")
    m.set_defaults(handler=_montecarlo)

    w = sub.add_parser("sweep", help="race figures over a grid of parameter values (CSV)",
                       description="Run the behavioural race over every combination of the "
                                   "given axes FIELD=START:STOP:N and write one CSV row each, "
                                   "with design-rule warnings (555 pulse shorter than the "
                                   "release, overdrive current and heating limits).")
    w.add_argument("axes", nargs="+", metavar="FIELD=START:STOP:N",
                   help="e.g. comparator.pot_ratio=0.5:0.8:7")
    w.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    w.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    add_quiet_option(w)
    w.add_argument("--csv", metavar="FILE", help="output CSV (default: stdout)")
    w.add_argument("--plot", metavar="DIR",
                   help="write DIR/sweep.png: trip temperature and release latency against "
                        "the first axis")
    w.set_defaults(handler=_sweep)
