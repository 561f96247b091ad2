"""``reflexsim race``: the reflex-versus-brain release race on defaults or given parameters."""

from __future__ import annotations

import argparse
import json
import os
import sys

from .options import (
    add_json_option,
    add_plot_option,
    board_from_args,
    common,
    path_text,
    png,
    wrote,
)

__all__ = ["register", "scenario_overrides", "load_board", "RACE_ESTIMATE_FROM",
           "RACE_MAX_SECONDS"]

#: PWM edges from which a behavioural race is estimated first and the estimate printed.
RACE_ESTIMATE_FROM = 100_000
#: Longest race started without asking (s): beyond it, refused unless confirmed on a terminal.
RACE_MAX_SECONDS = 3600.0


def _add_scenario(p: argparse.ArgumentParser) -> None:
    p.add_argument("--object-temp", type=float, metavar="C",
                   help="temperature of the held object (°C; default 60)")
    p.add_argument("--ambient", type=float, metavar="C", help="ambient temperature (°C)")
    p.add_argument("--contact", type=float, metavar="S", help="when contact starts (s)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="cap on simulated time (s); runs stop at their outcome before it")


def scenario_overrides(args: argparse.Namespace) -> dict:
    """Scenario values given on the command line (validated like any parameter)."""
    out = {}
    for flag, key in (("object_temp", "object_temp_c"), ("ambient", "ambient_c"),
                      ("contact", "contact_s"), ("duration", "duration_s")):
        v = getattr(args, flag, None)
        if v is not None:
            out[key] = v
    return out


def load_board(args: argparse.Namespace):
    """Parameters from ``--params``, then ``--set`` items, then command-line scenario values
    (a :class:`~reflexsim.params.BoardParams` checked to be runnable)."""
    from ..params import check_runnable, from_dict

    base = board_from_args(args)
    over = scenario_overrides(args)
    return check_runnable(from_dict({"scenario": over}, base=base) if over else base)


def _check_outputs(args: argparse.Namespace) -> None:
    """Every output path writable before the race runs."""
    from ..errors import UserError
    from .checks import check_writable

    if args.plot:
        check_writable(png(args.plot), "--plot")
    for flag, prefix, exts in (("--trace", args.trace, ("reflex.csv", "brain.csv")),
                               ("--events", args.events, ("reflex.jsonl", "brain.jsonl"))):
        if prefix and prefix.endswith(("/", os.sep)):  # not "DIR/.reflex.csv", hidden
            raise UserError(f"{flag} {prefix}: a PREFIX ends in a file name, e.g. "
                            f"{prefix}run (writes {prefix}run.{exts[0]})")
        for ext in exts if prefix else ():
            check_writable(f"{prefix}.{ext}", flag)
    if args.vcd:
        check_writable(args.vcd, "--vcd")


def _check_race_work(board) -> None:
    """A race whose brain PWM would take too long or too much memory is refused before it
    starts, naming the two parameters that set its size."""
    from ..workload import estimate_race, memory_limit_bytes
    from .checks import check_work

    edges, secs, nbytes = estimate_race(board)
    if edges < RACE_ESTIMATE_FROM:
        return
    b = board.brain
    what = (f"race with brain.pwm_hz = {b.pwm_hz:g} Hz for brain.open_time_s = "
            f"{b.open_time_s:g} s ({edges:.3g} PWM edges)")
    check_work(what, secs, nbytes, max_seconds=RACE_MAX_SECONDS,
               max_bytes=memory_limit_bytes())
    print(f"reflexsim: {what}: estimated at most {secs:.3g} s and {nbytes / 2**20:.4g} MiB",
          file=sys.stderr)


def _race(args: argparse.Namespace) -> int:
    board = load_board(args)
    _check_outputs(args)
    if args.engine == "cosim":
        from ..errors import UserError
        from ..race import run_race_cosim
        from .firmware import elf_for

        if args.plot or args.trace or args.events:
            raise UserError("--plot, --trace and --events need the behavioural engine; "
                            "with --engine cosim use --vcd FILE")
        result = run_race_cosim(board, vcd_path=args.vcd, elf=elf_for(args, board))
        if args.vcd:
            wrote(args.vcd)
        summary = result
        race = None
    else:
        if args.sketch or args.elf:
            from ..errors import UserError

            raise UserError("--sketch and --elf need --engine cosim (the firmware runs in "
                            "simavr)")
        _check_race_work(board)
        from ..race import run_race

        # The reflex run's trace feeds the motor design rules; the brain run's only the
        # outputs drawn or written from traces.
        traced = ("reflex", "brain") if args.plot or args.trace or args.events or args.vcd \
            else ("reflex",)
        race = run_race(board, record=True, traced=traced)
        summary = race.to_dict()
        for rule in summary["design_rules"] or ():
            if rule["exceeded"]:
                print(f"reflexsim: warning: {rule['rule']} {rule['value']:.3g} {rule['unit']} "
                      f"exceeds {rule['limit']:.3g} {rule['unit']} ({rule['note']})",
                      file=sys.stderr)
    if args.plot and race is not None:
        from ..plot import plot_race

        wrote(plot_race(race, png(args.plot)))
    if args.trace and race is not None:
        for run, res in (("reflex", race.reflex_run), ("brain", race.brain_run)):
            res.trace.to_csv(f"{args.trace}.{run}.csv")
            wrote(f"{args.trace}.{run}.csv")
    if args.events and race is not None:
        for run, res in (("reflex", race.reflex_run), ("brain", race.brain_run)):
            res.events.to_jsonl(f"{args.events}.{run}.jsonl")
            wrote(f"{args.events}.{run}.jsonl")
    if args.vcd and race is not None:
        from ..mcu.vcd import write_race_vcd

        write_race_vcd(args.vcd, {"reflex": race.reflex_run, "brain": race.brain_run},
                       max(float(race.reflex_run.trace.t_s[-1]),
                           float(race.brain_run.trace.t_s[-1])))
        wrote(args.vcd)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for path in ("reflex", "brain"):
            d = summary[path]
            if d["outcome"] != "released" and d["trip_s"] is None:
                print(f"{path:7s} {d['outcome']}: {d['reason']}")
                continue
            fmt = {k: ("—" if v is None else f"{v:.6f}") for k, v in d.items()
                   if k not in ("outcome", "reason", "first_actor")}
            line = (f"{path:7s} trip {fmt['trip_s']} s  drive {fmt['drive_s']} s  "
                    f"release {fmt['release_s']} s  (trip at {fmt['trip_temp_c']} °C")
            line += f", {d['first_actor']} first)" if d["first_actor"] else ")"
            print(line if d["outcome"] == "released" else f"{line}\n        {d['outcome']}: "
                  f"{d['reason']}")
        sm, st = summary["speedup_motion"], summary["speedup_total"]
        print(f"speed-up: motion {sm:.3f}×, total {st:.3f}×" if sm is not None and st is not None
              else "speed-up: n/a (defined when both paths release)")
        for w in summary.get("warnings", []):
            print(f"reflexsim: warning: {w}", file=sys.stderr)
    return 0


def register(sub) -> None:
    """Add ``race`` to the ``reflexsim`` subcommands."""
    p = sub.add_parser("race", help="race the reflex against the firmware brain (Fig. 4)",
                       description="Simulate the held object turning hot, once with the "
                                   "reflex and once brain-only, and compare the releases.")
    common(p)
    _add_scenario(p)
    p.add_argument("--engine", choices=("behavioural", "cosim"), default="behavioural",
                   help="brain model: behavioural timing model or the real firmware in simavr")
    add_json_option(p)
    add_plot_option(p, "draw Fig. 4 into this file")
    p.add_argument("--trace", metavar="PREFIX", type=path_text,
                   help="write both traces as PREFIX.*.csv")
    p.add_argument("--events", metavar="PREFIX", type=path_text,
                   help="write both event streams as JSON Lines")
    p.add_argument("--vcd", metavar="FILE", type=path_text,
                   help="write both runs as VCD: board logic levels and (cosim) MCU pins as "
                        "wires, v_div, v_cap, i_motor, ... as real variables")
    from .firmware import add_firmware_options

    add_firmware_options(p)
    p.set_defaults(handler=_race)
