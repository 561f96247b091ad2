"""``reflexsim tune`` and ``reflexsim montecarlo``: threshold settings and tolerance analysis."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from .cli_checks import SEED_MAX, check_work, check_writable, check_writable_dir, number
from .params import BoardParams, field_spec, load_toml

__all__ = ["register", "check_tune_target", "estimate_montecarlo", "MC_MAX_SECONDS",
           "SWEEP_MAX_POINTS"]

#: Longest run a command starts without asking (s): beyond it, refused unless confirmed on
#: a terminal.
MC_MAX_SECONDS = 3600.0
#: Variants timed by the pilot run behind a Monte Carlo estimate (one chunk's worth).
MC_PILOT = 512
#: Estimates are made (pilot run, printed) from this many variants on.
MC_ESTIMATE_FROM = 200_000
#: Grid points a sweep accepts at most (each one a race and a CSV row).
SWEEP_MAX_POINTS = 1_000_000
#: Memory one sweep row keeps for the plot (bytes): ~20 Python floats in a list, 32 B each.
SWEEP_ROW_BYTES = 1024


def _board(args: argparse.Namespace) -> BoardParams:
    return load_toml(args.params) if getattr(args, "params", None) else BoardParams()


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

    spec = load_spec(args.spec) if args.spec else None
    board = _board(args)
    if args.csv:
        check_writable(args.csv, "--csv")
    if args.plot:
        check_writable_dir(args.plot, "--plot")
    if args.n >= MC_ESTIMATE_FROM:
        secs, nbytes = estimate_montecarlo(board, args.n, spec)
        jobs = args.jobs or os.cpu_count() or 1
        secs /= max(1, jobs)
        check_work(f"montecarlo --n {args.n}", secs, nbytes, max_seconds=MC_MAX_SECONDS,
                   max_bytes=_memory_limit_bytes())
        print(f"reflexsim: montecarlo --n {args.n}: estimated {secs:.3g} s and "
              f"{nbytes / 2**20:.4g} MiB", file=sys.stderr)
    res = run_montecarlo(board, args.n, seed=args.seed, spec=spec, jobs=args.jobs)
    summary = res.summary()
    if args.csv:
        write_csv(res, args.csv)
    if args.plot:
        plot_histograms(res, args.plot)
    for rule, count in summary["design_rules"].items():
        if count:
            print(f"reflexsim: warning: {count} of {res.n} variants: {_RULE_TEXT[rule]}",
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


#: What each design rule of :mod:`reflexsim.vector` means, for warnings.
_RULE_TEXT = {
    "rule_pulse_short": "the 555 pulse ends before the fingers clear the object",
    "rule_current": "the overdrive's peak motor current exceeds motor.current_limit_a",
    "rule_heating": "the overdrive heats the winding beyond motor.winding_rise_limit_k",
}


def _parse_axis(text: str) -> tuple[str, list[float]]:
    """``FIELD=START:STOP:N`` to the field name and its N values (linear, inclusive)."""
    import numpy as np

    from .cli import UserError
    from .params import field_spec

    name, eq, rng = text.partition("=")
    parts = rng.split(":")
    if not eq or len(parts) != 3:
        raise UserError(f"sweep axis {text!r}: expected FIELD=START:STOP:N, "
                        "e.g. comparator.pot_ratio=0.5:0.8:7")
    spec = field_spec(name)  # unknown field: ParameterError naming it
    try:
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise UserError(f"sweep axis {text!r}: START and STOP must be numbers, N an integer") \
            from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise UserError(f"sweep axis {text!r}: START and STOP must be finite "
                        f"({spec.range_text()})")
    if not 1 <= n <= SWEEP_MAX_POINTS:
        raise UserError(f"sweep axis {text!r}: N must be in [1, {SWEEP_MAX_POINTS}]")
    values = np.linspace(start, stop, n)
    if spec.kind == "int":  # brain.averaging=2:8:4 -> 2, 4, 6, 8
        if not np.all(values == np.round(values)):
            raise UserError(f"sweep axis {text!r}: {name} is a whole number; START:STOP:N "
                            f"gives {', '.join(f'{v:g}' for v in values[:4])}...; choose N so "
                            "the steps are whole")
        return name, [int(v) for v in np.round(values)]
    # 12 significant digits: 0.7, not 0.7000000000000001, in the CSV and the parameters.
    return name, [float(f"{x:.12g}") for x in values]


def _sweep(args: argparse.Namespace) -> int:
    import csv
    import itertools

    from .params import ParameterError, check_runnable, with_value
    from .race import run_race
    from .vector import reflex_batch

    axes = [_parse_axis(a) for a in args.axes]
    base = _board(args)
    points = math.prod(len(v) for _, v in axes)
    for (name, vals) in axes:  # every value valid before the first race
        for v in (vals[0], vals[-1]):
            with_value(base, name, v)
    if args.csv:
        check_writable(args.csv, "--csv")
    if args.plot:
        check_writable_dir(args.plot, "--plot")
    if points > SWEEP_MAX_POINTS:
        from .cli import UserError

        raise UserError(f"sweep: {points} grid points, more than {SWEEP_MAX_POINTS}; make "
                        "the axes shorter")
    if points > 1000:
        import time

        first = base
        for (name, vals) in axes:
            first = with_value(first, name, vals[0])
        t0 = time.perf_counter()
        run_race(check_runnable(first), record=False)
        secs = (time.perf_counter() - t0) * points
        check_work(f"sweep of {points} points", secs, points * SWEEP_ROW_BYTES,
                   max_seconds=MC_MAX_SECONDS, max_bytes=_memory_limit_bytes())
        print(f"reflexsim: sweep of {points} points: estimated {secs:.3g} s", file=sys.stderr)
    out = open(args.csv, "w", newline="", encoding="utf-8") if args.csv else sys.stdout
    cols = ["reflex_trip_s", "reflex_trip_temp_c", "reflex_release_s", "brain_release_s",
            "reflex_release_latency_s", "speedup_total", "pulse_width_s",
            "i_peak_overdrive_a", "winding_rise_k"]
    rows: list[list] = []
    try:
        w = csv.writer(out)
        w.writerow([name for name, _ in axes] + cols + list(_RULE_TEXT))
        for combo in itertools.product(*(vals for _, vals in axes)):
            board = base
            for (name, _), v in zip(axes, combo, strict=True):
                board = with_value(board, name, v)
            where = ", ".join(f"{n}={v:g}" for (n, _), v in zip(axes, combo, strict=True))
            try:
                check_runnable(board)
            except ParameterError as exc:  # this point trips at rest: say so, leave it empty
                print(f"reflexsim: warning: {where}: {exc}; row left empty", file=sys.stderr)
                w.writerow(list(combo) + [""] * (len(cols) + len(_RULE_TEXT)))
                continue
            d = run_race(board, record=False).to_dict()
            r, b = d["reflex"], d["brain"]
            lat = (None if r["release_s"] is None or r["contact_s"] is None
                   else r["release_s"] - r["contact_s"])
            vec = (reflex_batch(board) if board.thermistor.model == "beta" else {})
            stress = [float(vec[k][0]) if vec else None
                      for k in ("pulse_width_s", "i_peak_overdrive_a", "winding_rise_k")]
            stress = [None if x is None or not math.isfinite(x) else x for x in stress]
            rules = [bool(vec[k][0]) if vec else False for k in _RULE_TEXT]
            row = [r["trip_s"], r["trip_temp_c"], r["release_s"], b["release_s"], lat,
                   d["speedup_total"], *stress]
            rows.append(list(combo) + row)
            w.writerow(list(combo) + ["" if x is None else repr(float(x)) for x in row]
                       + [str(x).lower() for x in rules])
            if r["trip_s"] is not None and r["release_s"] is None:
                print(f"reflexsim: warning: {where}: the reflex fired but the fingers never "
                      "cleared the object", file=sys.stderr)
            for rule, hit in zip(_RULE_TEXT, rules, strict=True):
                if hit:
                    print(f"reflexsim: warning: {where}: {_RULE_TEXT[rule]}", file=sys.stderr)
    finally:
        if out is not sys.stdout:
            out.close()
    if args.plot:
        _plot_sweep(axes, rows, args.plot)
    return 0


def _plot_sweep(axes, rows, directory) -> None:
    """Trip temperature and release latency against the first axis, one line per
    combination of the others; written to ``DIR/sweep.png``."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    na = len(axes)
    groups: dict[tuple, list[list]] = {}
    for row in rows:
        groups.setdefault(tuple(row[1:na]), []).append(row)
    fig, (ax_t, ax_l) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True,
                                     constrained_layout=True)
    for key, grp in groups.items():
        label = ", ".join(f"{n}={v:g}" for (n, _), v in zip(axes[1:], key, strict=True))
        x = [g[0] for g in grp]
        trip = [math.nan if g[na + 1] is None else g[na + 1] for g in grp]
        lat = [math.nan if g[na + 4] is None else g[na + 4] * 1e3 for g in grp]
        ax_t.plot(x, trip, "o-", label=label or None)
        ax_l.plot(x, lat, "o-", label=label or None)
    ax_t.ticklabel_format(axis="y", useOffset=False)
    ax_t.set_ylabel("reflex trip temperature (°C)")
    ax_l.set_ylabel("reflex release latency (ms)")
    ax_l.set_xlabel(axes[0][0])
    if na > 1:
        ax_t.legend(fontsize=7)
    fig.savefig(out_dir / "sweep.png", dpi=110)
    plt.close(fig)


def register(sub) -> None:
    """Add the ``tune``, ``montecarlo`` and ``sweep`` subcommands."""
    p = sub.add_parser("tune", help="potentiometer and firmware threshold for a trip temperature",
                       description="Closed-form potentiometer setting for a reflex trip "
                                   "temperature (or the inverse), confirmed on a simulated "
                                   "slow heating ramp.")
    p.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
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
    w.add_argument("--csv", metavar="FILE", help="output CSV (default: stdout)")
    w.add_argument("--plot", metavar="DIR",
                   help="write DIR/sweep.png: trip temperature and release latency against "
                        "the first axis")
    w.set_defaults(handler=_sweep)
