"""Co-simulation speed against free-running simavr on the same ELF, measured in one run.

``free``: the firmware alone in the simavr binding for the scenario's duration (no stops, no
board). ``cosim``: the same ELF as the brain of the behavioural board (brain-only race run:
PWM edges, 1 kHz ADC samples, UART lines). ``board``: the behavioural engine with no brain,
to split the co-simulation's cost into MCU, board and coupling. Runs are interleaved and the
best of ``repeats`` is kept, so background load on the machine affects both sides alike.
Goal (issue 4): ``cosim_vs_free`` (speed ratio) ≥ 0.7.
"""

from __future__ import annotations

import time
from dataclasses import replace

from reflexsim.engine import simulate
from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.cosim import simulate_cosim
from reflexsim.mcu.simavr import Mcu
from reflexsim.params import BoardParams


def _wall(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def run(quick: bool) -> dict:
    """Wall times (s), real-time factors and the co-sim/free speed ratio."""
    p = BoardParams()
    p = replace(p, hbridge=replace(p.hbridge, override_enabled=False))
    t_sim = p.scenario.duration_s
    elf = build_firmware(p).elf
    simulate_cosim(p, elf=elf, record=False)  # warm-up: shim build/load, imports
    repeats = 1 if quick else 3
    free, cosim, board = [], [], []
    for _ in range(repeats):
        free.append(_wall(lambda: Mcu(elf).run_until(t_sim)))
        cosim.append(_wall(lambda: simulate_cosim(p, elf=elf, record=False)))
        board.append(_wall(lambda: simulate(p, brain=False, record=False)))
    f, c, b = min(free), min(cosim), min(board)
    return {
        "simulated_s": t_sim,
        "free_simavr_wall_s": round(f, 4),
        "cosim_wall_s": round(c, 4),
        "board_only_wall_s": round(b, 4),
        "cosim_vs_free": round(f / c, 3),
        "realtime_factor_free": round(t_sim / f, 3),
        "realtime_factor_cosim": round(t_sim / c, 3),
        "coupling_overhead_s": round(c - f - b, 4),
        "repeats": repeats,
    }
