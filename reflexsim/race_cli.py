"""``reflexsim race``: the reflex-versus-brain release race on defaults or given parameters."""

from __future__ import annotations

import argparse
import json
import sys

from .params import BoardParams, check_runnable, from_dict, load_toml

__all__ = ["register", "scenario_overrides", "load_board"]


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    p.add_argument("--object-temp", type=float, metavar="C",
                   help="temperature of the held object (°C; default 60)")
    p.add_argument("--ambient", type=float, metavar="C", help="ambient temperature (°C)")
    p.add_argument("--contact", type=float, metavar="S", help="when contact starts (s)")
    p.add_argument("--duration", type=float, metavar="S", help="simulated time (s)")


def scenario_overrides(args: argparse.Namespace) -> dict:
    """Scenario values given on the command line (validated like any parameter)."""
    out = {}
    for flag, key in (("object_temp", "object_temp_c"), ("ambient", "ambient_c"),
                      ("contact", "contact_s"), ("duration", "duration_s")):
        v = getattr(args, flag, None)
        if v is not None:
            out[key] = v
    return out


def load_board(args: argparse.Namespace) -> BoardParams:
    """Parameters from ``--params`` plus command-line scenario values."""
    base = load_toml(args.params) if getattr(args, "params", None) else BoardParams()
    over = scenario_overrides(args)
    return check_runnable(from_dict({"scenario": over}, base=base) if over else base)


def _check_outputs(args: argparse.Namespace) -> None:
    """Every output path writable before the race runs."""
    from .cli_checks import check_writable

    if args.plot:
        check_writable(args.plot, "--plot")
    for flag, prefix, exts in (("--trace", args.trace, ("reflex.csv", "brain.csv")),
                               ("--events", args.events, ("reflex.jsonl", "brain.jsonl"))):
        for ext in exts if prefix else ():
            check_writable(f"{prefix}.{ext}", flag)
    if args.vcd:
        check_writable(args.vcd, "--vcd")


def _race(args: argparse.Namespace) -> int:
    board = load_board(args)
    _check_outputs(args)
    if args.engine == "cosim":
        from .mcu.cosim import run_race_cosim

        result = run_race_cosim(board, vcd_path=args.vcd)
        summary = result
        race = None
    else:
        if args.vcd:
            from .cli import UserError

            raise UserError("--vcd needs --engine cosim (the digital pins of the real firmware)")
        from .race import run_race

        race = run_race(board, record=bool(args.plot or args.trace))
        summary = race.to_dict()
    if args.plot and race is not None:
        from .plot import plot_race

        plot_race(race, args.plot)
        print(f"plot written to {args.plot}", file=sys.stderr)
    if args.trace and race is not None:
        race.reflex_run.trace.to_csv(f"{args.trace}.reflex.csv")
        race.brain_run.trace.to_csv(f"{args.trace}.brain.csv")
    if args.events and race is not None:
        race.reflex_run.events.to_jsonl(f"{args.events}.reflex.jsonl")
        race.brain_run.events.to_jsonl(f"{args.events}.brain.jsonl")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for path in ("reflex", "brain"):
            d = summary[path]
            fmt = {k: ("—" if v is None else f"{v:.6f}") for k, v in d.items()}
            print(f"{path:7s} trip {fmt['trip_s']} s  drive {fmt['drive_s']} s  "
                  f"release {fmt['release_s']} s  (trip at {fmt['trip_temp_c']} °C)")
        sm, st = summary["speedup_motion"], summary["speedup_total"]
        print(f"speed-up: motion {sm:.3f}×, total {st:.3f}×" if sm and st
              else "speed-up: n/a (a path did not release)")
    return 0


def register(sub) -> None:
    """Add ``race`` to the ``reflexsim`` subcommands."""
    p = sub.add_parser("race", help="race the reflex against the firmware brain (Fig. 4)",
                       description="Simulate the held object turning hot, once with the "
                                   "reflex and once brain-only, and compare the releases.")
    _add_common(p)
    p.add_argument("--engine", choices=("behavioural", "cosim"), default="behavioural",
                   help="brain model: behavioural timing model or the real firmware in simavr")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="draw Fig. 4 into this file")
    p.add_argument("--trace", metavar="PREFIX", help="write both traces as PREFIX.*.csv")
    p.add_argument("--events", metavar="PREFIX", help="write both event streams as JSON Lines")
    p.add_argument("--vcd", metavar="FILE", help="with --engine cosim: digital pins as VCD")
    p.set_defaults(handler=_race)
