"""Behavioural engine against ngspice: the whole-board race, and a 200-point 555 sweep.

Both comparisons are measured in one run on this machine: the behavioural side and the
ngspice side on the same scenario / the same (R, C) points, reporting the speed ratio and the
agreement of the results.
"""

from __future__ import annotations

import math
import time

import numpy as np

from reflexsim.blocks.timer555 import trigger_level_v
from reflexsim.params import BoardParams, with_value
from reflexsim.spice import render, run_batch, run_cli
from reflexsim.spice.board_check import spice_board_times

SWEEP_POINTS = 200
SEED = 20240601  # the (R, C) points are drawn log-uniformly with this seed


def _race(quick: bool) -> dict:
    from reflexsim.engine import simulate

    board = BoardParams()
    reps = 3 if quick else 20
    t0 = time.perf_counter()
    for _ in range(reps):
        res = simulate(board, brain=True)
    t_beh = (time.perf_counter() - t0) / reps
    ev = {}
    for e in res.events:
        ev.setdefault(e.kind, e)
    over = {"tb_brain_open_s": ev["brain.release_cmd"].t_s
            if "brain.release_cmd" in ev else 1e3,
            "tb_reset_low_s": ev["monostable.reset"].t_s if "monostable.reset" in ev else 1e3,
            "tb_reset_high_s": ev["monostable.reset_release"].t_s
            if "monostable.reset_release" in ev else 1.001e3}
    if "brain.release_cmd" in ev:
        over["brain_drive_duty"] = float(ev["brain.release_cmd"].data["duty"])
    if over["tb_reset_high_s"] <= over["tb_reset_low_s"]:
        over["tb_reset_high_s"] = over["tb_reset_low_s"] + 1.0
    text = render("reflex_board", board, over)
    t0 = time.perf_counter()
    tr = run_cli(text, "reflex_board.cir")
    t_spice = time.perf_counter() - t0
    rel_b = ev["release.clear"].t_s - board.scenario.contact_s
    rel_s = spice_board_times(board, tr)["release"] - board.scenario.contact_s
    return {
        "race_behavioural_s": t_beh,
        "race_ngspice_s": t_spice,
        "race_speed_ratio": t_spice / t_beh,
        "race_release_behavioural_s": rel_b,
        "race_release_ngspice_s": rel_s,
        "race_release_rel_error": abs(rel_s - rel_b) / rel_b,
    }


def _sweep(quick: bool) -> dict:
    n = 20 if quick else SWEEP_POINTS
    rng = np.random.default_rng(SEED)
    r = 10 ** rng.uniform(3.0, 6.0, n)       # 1 kΩ – 1 MΩ
    c = 10 ** rng.uniform(-9.0, -5.0, n)     # 1 nF – 10 µF
    base = BoardParams()
    p = base.timer555
    vcc = p.supply_v
    t0 = time.perf_counter()
    v0 = vcc * p.r_discharge_ohm / (r + p.r_discharge_ohm)
    width_b = r * c * np.log((vcc - v0) / trigger_level_v(p))  # vectorised closed form
    t_beh = time.perf_counter() - t0
    texts = []
    for ri, ci, wi in zip(r, c, width_b, strict=True):
        b = with_value(with_value(base, "timer555.r_timing_ohm", float(ri)),
                       "timer555.c_timing_f", float(ci))
        stop = 1.5 * wi
        texts.append(render("ne555", b, {
            "tb_trig_on": 0.01 * wi, "tb_trig_off": 0.02 * wi, "tb_trig2_on": 10 * stop,
            "tb_trig2_off": 11 * stop, "tb_rst_on": 20 * stop, "tb_rst_off": 21 * stop,
            "tb_stop": stop, "tb_max_step": wi / 200, "tb_edge": min(10e-9, 1e-3 * wi)}))
    t0 = time.perf_counter()
    traces = run_batch(texts, "ne555.cir")
    t_spice = time.perf_counter() - t0
    from reflexsim.spice.metrics import crossing_time

    width_s = np.array([crossing_time(tr.t_s, tr["out"], vcc / 2, False)
                        - crossing_time(tr.t_s, tr["out"], vcc / 2, True) for tr in traces])
    err = np.abs(width_s - width_b) / width_b
    return {
        "sweep_points": n,
        "sweep_behavioural_s": t_beh,
        "sweep_ngspice_s": t_spice,
        "sweep_speed_ratio": t_spice / max(t_beh, 1e-9),
        "sweep_max_rel_error": float(np.nanmax(err)) if np.all(np.isfinite(err)) else math.inf,
    }


def run(quick: bool) -> dict:
    """Both measurements (``quick``: fewer repetitions and sweep points)."""
    return {**_race(quick), **_sweep(quick)}
