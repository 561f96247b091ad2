"""``reflexsim tune`` and ``reflexsim montecarlo``: threshold settings and tolerance analysis."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from .cli_checks import SEED_MAX, check_work, check_writable, check_writable_dir, number
from .params import SET_HELP, BoardParams, apply_sets, field_spec, load_toml
from .progress import add_quiet_option

__all__ = ["register", "check_tune_target", "estimate_montecarlo", "MC_MAX_SECONDS",
           "SWEEP_MAX_POINTS"]

#: Longest run a command starts without asking (s): beyond it, refused unless confirmed on
#: a terminal.
MC_MAX_SECONDS = 3600.0
#: Variants timed by the pilot run behind a Monte Carlo estimate (one chunk's worth).
MC_PILOT = 512
#: Estimates are made (pilot run, printed) from this many variants on.
MC_ESTIMATE_FROM = 200_000
#: Grid points a sweep accepts at most (each one a board built first, a race and a CSV row).
SWEEP_MAX_POINTS = 1_000_000
#: Memory one sweep grid point keeps (bytes): its BoardParams (~60 fields) and its row.
SWEEP_ROW_BYTES = 8192
#: Sweeps from this many points on are timed first (one race) and the estimate printed.
SWEEP_ESTIMATE_FROM = 1000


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
    board = _board(args)
    if args.trip_temp is not None:
        from .tune import trip_to_pot

        trip_to_pot(args.trip_temp, board)  # the board's reach first: "trips between ..."
        check_tune_target(board, args.trip_temp, "--trip-temp")
    res = tune(board, trip_temp_c=args.trip_temp, pot_ratio=args.pot_ratio,
               simulate_ramp=not args.no_sim)
    if args.pot_ratio is not None:
        check_tune_target(board, res.trip_temp_c, f"--pot-ratio {args.pot_ratio:g}")
    if res.adc_threshold is None:
        raise UserError(f"trip temperature {res.trip_temp_c:.2f} °C: the firmware's ADC never "
                        "reads it (the divider does not reach that code); the brain could "
                        "not follow this threshold")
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


def check_tune_target(board: BoardParams, trip_c: float, what: str) -> None:
    """Refuse a trip temperature the board or the firmware cannot use, saying why.

    The firmware's threshold (``brain.threshold_c``) must hold it, and it must lie above the
    scenario's ambient air: a comparator set below ambient trips as soon as it is powered
    and the 555 could never be handed back.

    Raises
    ------
    UserError
        Naming ``what``, the value (°C) and the allowed range.
    """
    from .cli import UserError

    spec = field_spec("brain.threshold_c")
    lo, hi = spec.lo, spec.hi
    amb = board.scenario.ambient_c
    if not lo <= trip_c <= hi:
        raise UserError(f"{what}: {trip_c:g} °C is outside the firmware threshold's range "
                        f"[{lo:g}, {hi:g}] °C (brain.threshold_c, an int16 in 0.01 °C)")
    if trip_c <= amb:
        raise UserError(f"{what}: {trip_c:g} °C is not above the ambient "
                        f"{amb:g} °C (scenario.ambient_c): the reflex would fire at rest; "
                        f"allowed ({amb:g}, {hi:g}] °C")


def estimate_montecarlo(board: BoardParams, n: int, spec) -> tuple[float, float]:
    """``(seconds, bytes)`` a Monte Carlo run of ``n`` variants needs, scaled from a pilot
    run of :data:`MC_PILOT` variants on this machine (wall time in this process; peak memory
    as twice the result columns: the chunks and their concatenation)."""
    import time

    from .montecarlo import run_montecarlo

    t0 = time.perf_counter()
    pilot = run_montecarlo(board, MC_PILOT, seed=0, spec=spec)
    dt = time.perf_counter() - t0
    per_variant = sum(c.nbytes for c in pilot.columns.values()) / MC_PILOT
    return dt * n / MC_PILOT, 2.0 * per_variant * n


def _memory_limit_bytes() -> float:
    """Half the machine's physical memory."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2
    except (ValueError, OSError):  # pragma: no cover - not POSIX
        return 2.0**31


def _montecarlo(args: argparse.Namespace) -> int:
    from .montecarlo import load_spec, plot_histograms, run_montecarlo, write_csv
    from .progress import progress

    spec = load_spec(args.spec) if args.spec else None
    board = _board(args)
    if args.csv:
        check_writable(args.csv, "--csv")
    if args.plot:
        check_writable_dir(args.plot, "--plot")
    if args.n >= MC_ESTIMATE_FROM:
        secs, nbytes = estimate_montecarlo(board, args.n, spec)
        secs /= max(1, args.jobs or os.cpu_count() or 1)
        check_work(f"montecarlo --n {args.n}", secs, nbytes, max_seconds=MC_MAX_SECONDS,
                   max_bytes=_memory_limit_bytes())
        print(f"reflexsim: montecarlo --n {args.n}: estimated {secs:.3g} s and "
              f"{nbytes / 2**20:.4g} MiB", file=sys.stderr)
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
    for why, count in summary["no_release_reasons"].items():
        print(f"    {count} without a release: {why}")
    print(f"  yield                  {summary['yield']:.3%}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import csv

    from tqdm import tqdm

    from .progress import progress
    from .sweep import COLUMNS, RULES, build_grid, parse_axis, plot_sweep, sweep_rows

    axes = [parse_axis(a) for a in args.axes]
    base = _board(args)
    if args.csv:
        check_writable(args.csv, "--csv")
    if args.plot:
        check_writable_dir(args.plot, "--plot")
    points = math.prod(len(a.values) for a in axes)
    if points > SWEEP_MAX_POINTS:
        from .cli import UserError

        raise UserError(f"sweep: {points} grid points, more than {SWEEP_MAX_POINTS}; make "
                        "the axes shorter")
    if points >= SWEEP_ESTIMATE_FROM:
        _estimate_sweep(base, axes, points)
    grid = build_grid(base, axes)
    out = open(args.csv, "w", newline="", encoding="utf-8") if args.csv else sys.stdout
    done: list[tuple[tuple[float, ...], dict]] = []
    bar = progress(len(grid), "sweep", "point", quiet=args.quiet)
    try:
        w = csv.writer(out)
        w.writerow([a.name for a in axes] + list(COLUMNS))
        for combo, row in _runnable_rows(grid, sweep_rows, COLUMNS, RULES):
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


def _runnable_rows(grid, sweep_rows, columns, rules):
    """:func:`reflexsim.sweep.sweep_rows`, with a point whose board trips at rest (ambient
    above the trip level: no race to run) given an empty row and the reason as its note."""
    from .params import ParameterError, check_runnable

    for combo, board in grid:
        try:
            check_runnable(board)
        except ParameterError as exc:
            row = dict.fromkeys(columns)
            row.update(dict.fromkeys(rules, False), note=str(exc))
            yield combo, row
            continue
        yield from sweep_rows([(combo, board)])


def _estimate_sweep(base: BoardParams, axes, points: int) -> None:
    """Time one grid point's race and refuse (or confirm) the whole grid beyond the limits."""
    import time

    from .sweep import build_grid, sweep_rows

    first = build_grid(base, [type(a)(a.name, a.values[:1]) for a in axes])
    t0 = time.perf_counter()
    for _ in sweep_rows(first):
        pass
    secs = (time.perf_counter() - t0) * points
    check_work(f"sweep of {points} points", secs, points * SWEEP_ROW_BYTES,
               max_seconds=MC_MAX_SECONDS, max_bytes=_memory_limit_bytes())
    print(f"reflexsim: sweep of {points} points: estimated {secs:.3g} s", file=sys.stderr)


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
    g.add_argument("--trip-temp", type=number("degC"), metavar="C",
                   help="wanted trip temperature (°C)")
    g.add_argument("--pot-ratio", type=number("1", 0.0, 1.0, lo_open=True, hi_open=True),
                   metavar="R",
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
    m.add_argument("--n", type=number("variants", 1, 10**12, integer=True), default=10_000,
                   help="number of variants (default 10000)")
    m.add_argument("--seed", type=number("", 0, SEED_MAX, integer=True), default=0,
                   help="random seed (default 0)")
    m.add_argument("--jobs", type=number("processes", 0, 4096, integer=True), nargs="?",
                   default=1, const=0, metavar="N",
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
