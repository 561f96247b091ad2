#!/usr/bin/env python3
"""A board variant: a second thermistor on the other finger, OR-ed into the 555 trigger.

The paper's board has one NTC bead, on the finger the Arduino also reads (A0). Here the other
finger carries a second bead with its own divider and the LM393's second half; the two
open-collector outputs share the one pull-up on the 555's trigger, so whichever finger gets
hot first pulls the trigger low. The variant is the paper's board plus three parts and three
wires; it races with the library's own race function.

    python examples/two_thermistors.py                       # fingers at 30 and 60 °C
    python examples/two_thermistors.py --finger1-temp 60 --finger2-temp 80
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from functools import partial

from reflexsim.blocks.comparator import Comparator, OpenCollectorNode
from reflexsim.blocks.thermal import BeadThermal
from reflexsim.blocks.thermistor import NtcDivider
from reflexsim.board import ReflexBoard
from reflexsim.params import BoardParams
from reflexsim.race import run_race

__all__ = ["two_thermistor_board", "race_both", "main"]


def two_thermistor_board(p: BoardParams, finger2_temp_c: float) -> ReflexBoard:
    """The paper's board with a second bead (object at ``finger2_temp_c``, °C, on the other
    finger) whose comparator is wired-OR with the first onto the trigger node."""
    s, sc = p.supply, p.scenario
    divider = NtcDivider(p.thermistor, s.logic_v, p.comparator.bias_current_a)
    return ReflexBoard(
        p,
        extra_parts=[
            OpenCollectorNode("node", p.comparator, s.logic_v, inputs=("sink", "sink2")),
            BeadThermal("thermal2", p.thermal, divider, finger2_temp_c, sc.ambient_c,
                        label="2"),
            Comparator("comparator2", p.comparator, s.logic_v, divider, label="2"),
        ],
        extra_wires=[
            ("contact.contact", "thermal2.contact"),
            ("thermal2.temp", "comparator2.temp"),
            ("comparator2.sink", "node.sink2"),
        ],
    )


def race_both(finger1_temp_c: float, finger2_temp_c: float, p: BoardParams | None = None,
              duration_s: float = 2.0):
    """The race on the paper's board (finger 1 only) and on the variant, each run capped at
    ``duration_s`` (s).

    The brain reads finger 1 only: with finger 2 hot and finger 1 cold it keeps resetting a
    555 that the second comparator re-fires, so its run never settles; the cap ends it.

    Returns
    -------
    paper, variant : RaceResult
    """
    p = p or BoardParams()
    p = replace(p, scenario=replace(p.scenario, object_temp_c=finger1_temp_c,
                                    duration_s=duration_s))
    paper = run_race(p, record=False)
    variant = run_race(p, record=False,
                       board=partial(two_thermistor_board, finger2_temp_c=finger2_temp_c))
    return paper, variant


def _ms(t: float | None) -> str:
    return "-" if t is None else f"{t * 1e3:.2f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--finger1-temp", type=float, default=30.0,
                    help="object temperature at the first finger, °C (default 30)")
    ap.add_argument("--finger2-temp", type=float, default=60.0,
                    help="object temperature at the second finger, °C (default 60)")
    args = ap.parse_args(argv)
    for name, t in (("--finger1-temp", args.finger1_temp), ("--finger2-temp", args.finger2_temp)):
        if not -40.0 <= t <= 150.0:
            ap.exit(2, f"error: {name} must be within -40 to 150 °C, not {t:g}\n")
    paper, variant = race_both(args.finger1_temp, args.finger2_temp)
    print(f"fingers at {args.finger1_temp:g} °C (A0, the brain's) and {args.finger2_temp:g} °C;"
          " runs capped at 2 s; times in ms from t = 0")
    print(f"{'board':16s} {'path':6s} {'trip':>8s} {'release':>8s}  outcome")
    for label, race in (("paper", paper), ("two thermistors", variant)):
        for path, r in (("reflex", race.reflex), ("brain", race.brain)):
            print(f"{label:16s} {path:6s} {_ms(r.trip_s):>8s} {_ms(r.release_s):>8s}  "
                  f"{r.outcome}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
