"""Co-simulation speed against free-running simavr on the same ELF, measured in one run.

All runs simulate the brain-only race run over ``WINDOW_S`` (the whole window, not stopped at
the release, so that every run simulates the same time): the firmware sees the
object heat up, detects, opens with PWM on D6 (~800 edges), logs over the UART, senses the
reflex and resets the 555, so it is as busy as in the co-simulation.

``free``: the ELF alone in the simavr binding, fed *the same stimulus* as the co-simulation
(the recorded ADC millivolts at each sample-and-hold instant and the Q-sense pin changes at
their cycles) from C, with no host call while running: the cost of simulating the firmware
itself. The replay is checked to reproduce the co-simulation's pin changes exactly.
``cosim``: the same ELF as the brain of the behavioural board (ADC samples served from C by
the schedule of the board's trajectory, :mod:`reflexsim.mcu.schedule`). ``cosim_host``: the
same with every sample served by the host (the shim stops at each sample-and-hold instant,
as before issue 11). ``board``: the behavioural engine alone, driven with the MCU output
edges the co-simulation produced (its own cost for the same inputs). ``free_idle``: the old
reference (A0 at 0 V, D2 untouched: the firmware idles, no PWM), for comparison. Runs are
interleaved and the best of ``repeats`` is kept, so background load affects all alike; the
``*_cpu_s`` figures are this thread's CPU time (the whole co-simulation, C included, runs in
it), which other processes do not inflate.

Goal (issue 11): ``cosim_vs_free`` ≥ 0.9 (issue 4's was 0.7). ``coupling_overhead_frac`` =
(cosim − free − board) / free is the coupling alone (MCU stops, sample service, pin
hand-over, UART lines); ``board_frac`` = board / free the engine's own share, which
bounds the ratio at free / (free + board) however lean the coupling.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import replace

from reflexsim.board import paper_board
from reflexsim.engine import Simulator
from reflexsim.engine import run as run_engine
from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.cosim import PIN_MAP, FirmwareBrain, replay_free_running, simulate_cosim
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
#: Issue 11: the co-simulation at least this fraction of free-running simavr's speed.
GOAL_COSIM_VS_FREE = 0.9


def _cosim_host(p: BoardParams, elf) -> FirmwareBrain:
    """The co-simulation with every ADC sample served by the host."""
    brain = FirmwareBrain(elf, p, serve_in_c=False)
    run_engine(Simulator(paper_board(p), record=False), brain, p.scenario.duration_s)
    return brain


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
    free, cosim, board, idle, host = [], [], [], [], []
    faithful = True
    for _ in range(repeats):
        *t, m = _wall(lambda: replay_free_running(elf, brain, t_sim, p.supply.logic_v))
        free.append(t)
        faithful &= m.pin_changes == brain.pin_log and m.replay_left == 0
        cosim.append(_wall(lambda: simulate_cosim(p, elf=elf, record=False,
                                                  until="duration"))[:2])
        board.append(_wall(lambda: run_engine(Simulator(paper_board(p), record=False),
                                              _EdgeReplay(edges), t_sim))[:2])
        idle.append(_wall(lambda: Mcu(elf, vcc_v=p.supply.logic_v).run_until(t_sim))[:2])
        host.append(_wall(lambda: _cosim_host(p, elf))[:2])
    f, c, b, i, h = (min(x[0] for x in v) for v in (free, cosim, board, idle, host))
    # Each repeat's own ratio (its free and co-simulated runs side by side), median.
    ratio_median = statistics.median(fr[0] / co[0] for fr, co in zip(free, cosim, strict=True))
    # CPU time of this thread (everything runs in it): insensitive to other processes.
    fc, cc, bc, hc = (min(x[1] for x in v) for v in (free, cosim, board, host))
    return {
        "simulated_s": t_sim,
        "free_simavr_wall_s": round(f, 4),
        "cosim_wall_s": round(c, 4),
        "board_only_wall_s": round(b, 4),
        "free_idle_simavr_wall_s": round(i, 4),
        "cosim_host_served_wall_s": round(h, 4),
        "cosim_vs_free": round(f / c, 3),
        "cosim_vs_free_median": round(ratio_median, 3),
        "board_only_wall_median_s": round(statistics.median(x[0] for x in board), 4),
        "cosim_host_served_vs_free": round(f / h, 3),
        "cosim_vs_free_plus_board": round((f + b) / c, 3),
        "realtime_factor_free": round(t_sim / f, 3),
        "realtime_factor_cosim": round(t_sim / c, 3),
        "coupling_overhead_s": round(c - f - b, 4),
        "coupling_overhead_frac": round((c - f - b) / f, 3),
        "board_frac": round(b / f, 3),
        "free_simavr_cpu_s": round(fc, 4),
        "cosim_cpu_s": round(cc, 4),
        "board_only_cpu_s": round(bc, 4),
        "cosim_vs_free_cpu": round(fc / cc, 3),
        "coupling_overhead_frac_cpu": round((cc - fc - bc) / fc, 3),
        "cosim_host_served_cpu_s": round(hc, 4),
        "cosim_host_served_vs_free_cpu": round(fc / hc, 3),
        "bound_free_over_free_plus_board_cpu": round(fc / (fc + bc), 3),
        "replay_matches_cosim": bool(faithful),
        "pwm_edges": sum(1 for e in edges if e[1] == "cmd2"),
        "adc_samples": len(brain.adc_log),
        "adc_samples_served_in_c": brain.samples_served_in_c,
        "adc_schedules_built": brain.schedules_built,
        "repeats": repeats,
        "goals_met": {"cosim_vs_free_ge_0.9": f / c >= GOAL_COSIM_VS_FREE,
                      "cosim_vs_free_cpu_ge_0.9": fc / cc >= GOAL_COSIM_VS_FREE},
    }
