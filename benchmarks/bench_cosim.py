"""Co-simulation speed against free-running simavr on the same ELF, measured in one run.

All runs simulate the brain-only race run over ``WINDOW_S`` (the whole window, not stopped at
the release, so that every run simulates the same time): the firmware sees the
object heat up, detects, opens with PWM on D6 (~800 edges), logs over the UART, senses the
reflex and resets the 555, so it is as busy as in the co-simulation.

``free``: the ELF alone in the simavr binding, fed *the same stimulus* as the co-simulation
(the recorded ADC millivolts at each sample-and-hold instant and the Q-sense pin changes at
their cycles) from C, with no host call while running: the cost of simulating the firmware
itself. The replay is checked to reproduce the co-simulation's pin changes exactly.
``cosim``: the same ELF as the brain of the behavioural board. ``board``: the behavioural
engine alone, driven with the MCU output edges the co-simulation produced (its own cost for
the same inputs). ``free_idle``: the old reference (A0 at 0 V, D2 untouched: the firmware
idles, no PWM), for comparison. Runs are interleaved and the best of ``repeats`` is kept, so
background load affects all alike; the ``*_cpu_s`` figures are this thread's CPU time (the
whole co-simulation, C included, runs in it), which other processes do not inflate.

Goal (issue 4): ``cosim_vs_free`` ≥ 0.7. ``coupling_overhead_frac`` = (cosim − free −
board) / free is the coupling alone (MCU stops, sample service, pin hand-over, UART lines).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from reflexsim.engine import Simulator
from reflexsim.engine import run as run_engine
from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.cosim import PIN_MAP, replay_free_running, simulate_cosim
from reflexsim.mcu.simavr import Mcu
from reflexsim.params import BoardParams


class _EdgeReplay:
    """Engine controller applying recorded MCU output edges ``(t_s, pin, level)``."""

    def __init__(self, edges: list[tuple[float, str, int]]) -> None:
        self.edges, self.i = edges, 0

    def start(self, sim: Simulator) -> None:
        """Nothing to do at t = 0."""

    def next_action_s(self, sim: Simulator, t_limit_s: float) -> float:
        """Time of the next recorded edge."""
        return self.edges[self.i][0] if self.i < len(self.edges) else math.inf

    def act(self, sim: Simulator) -> None:
        """Apply the edges due now."""
        while self.i < len(self.edges) and self.edges[self.i][0] <= sim.t_s:
            _, pin, level = self.edges[self.i]
            sim.set_pin(pin, bool(level))
            self.i += 1


def _wall(fn) -> tuple[float, float, object]:
    """Wall time (s), this thread's CPU time (s) and the result of ``fn()``."""
    t0, c0 = time.perf_counter(), time.thread_time()
    out = fn()
    return time.perf_counter() - t0, time.thread_time() - c0, out

#: Simulated window of every run (s): the default race's brain run opens at 0.76 s and its
#: PWM ends 0.4 s later.
WINDOW_S = 1.5


def run(quick: bool) -> dict:
    """Wall times (s), real-time factors, the co-sim/free speed ratio and the coupling's
    share."""
    p = BoardParams()
    p = replace(p, hbridge=replace(p.hbridge, override_enabled=False),
                scenario=replace(p.scenario, duration_s=WINDOW_S))
    t_sim = p.scenario.duration_s
    elf = build_firmware(p).elf
    # Warm-up, and the stimulus to replay.
    _, brain = simulate_cosim(p, elf=elf, record=False, until="duration")
    edges = [(c.cycle / brain.f, PIN_MAP[c.pin], c.level) for c in brain.pin_log
             if c.pin in PIN_MAP and not c.external]
    repeats = 1 if quick else 5
    free, cosim, board, idle = [], [], [], []
    faithful = True
    for _ in range(repeats):
        *t, m = _wall(lambda: replay_free_running(elf, brain, t_sim, p.supply.logic_v))
        free.append(t)
        faithful &= m.pin_changes == brain.pin_log and m.replay_left == 0
        cosim.append(_wall(lambda: simulate_cosim(p, elf=elf, record=False,
                                                  until="duration"))[:2])
        board.append(_wall(lambda: run_engine(Simulator(p, record=False), _EdgeReplay(edges),
                                              t_sim))[:2])
        idle.append(_wall(lambda: Mcu(elf, vcc_v=p.supply.logic_v).run_until(t_sim))[:2])
    f, c, b, i = (min(x[0] for x in v) for v in (free, cosim, board, idle))
    # CPU time of this thread (everything runs in it): insensitive to other processes.
    fc, cc, bc = (min(x[1] for x in v) for v in (free, cosim, board))
    return {
        "simulated_s": t_sim,
        "free_simavr_wall_s": round(f, 4),
        "cosim_wall_s": round(c, 4),
        "board_only_wall_s": round(b, 4),
        "free_idle_simavr_wall_s": round(i, 4),
        "cosim_vs_free": round(f / c, 3),
        "cosim_vs_free_plus_board": round((f + b) / c, 3),
        "realtime_factor_free": round(t_sim / f, 3),
        "realtime_factor_cosim": round(t_sim / c, 3),
        "coupling_overhead_s": round(c - f - b, 4),
        "coupling_overhead_frac": round((c - f - b) / f, 3),
        "free_simavr_cpu_s": round(fc, 4),
        "cosim_cpu_s": round(cc, 4),
        "board_only_cpu_s": round(bc, 4),
        "cosim_vs_free_cpu": round(fc / cc, 3),
        "coupling_overhead_frac_cpu": round((cc - fc - bc) / fc, 3),
        "replay_matches_cosim": bool(faithful),
        "pwm_edges": sum(1 for e in edges if e[1] == "cmd2"),
        "adc_samples": len(brain.adc_log),
        "repeats": repeats,
    }
