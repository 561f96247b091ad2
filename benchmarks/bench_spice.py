"""Behavioural engine against ngspice at equal accuracy: the whole-board race, a 555 sweep.

How the comparison is made (one run on this machine):

- race: ngspice runs ``netlists/reflex_board.cir`` at a sequence of maximum steps, coarse to
  fine; the first (loosest) step whose release time is within ``ACCURACY`` (1e-4 relative)
  of the behavioural one is the reference. Its speed is ngspice's own "Total analysis time"
  (process start-up and raw-file reading excluded; the wall time with them is reported too)
  against the wall time of the behavioural reflex run (mean over repetitions, in-process).
  Both stop once the release is decided: the engine at its ``release.clear`` event, ngspice
  at ``tb_stop_s``, ``STOP_MARGIN`` past the behavioural release;
- 555 sweep: 200 (R, C) points, the vectorised engine (:func:`reflexsim.vector.reflex_batch`,
  the whole reflex path of every variant in one call) against ngspice's analysis times of the
  200 testbenches (summed), with the widths' worst relative disagreement.
"""

from __future__ import annotations

import math
import time

import numpy as np

from reflexsim.params import BoardParams, with_value
from reflexsim.spice import render
from reflexsim.spice.board_check import spice_board_times
from reflexsim.spice.metrics import crossing_time
from reflexsim.spice.runner import run_cli_timed

SWEEP_POINTS = 200
SEED = 20240601  # the (R, C) points are drawn log-uniformly with this seed
ACCURACY = 1e-4  # release-time agreement the ngspice reference must reach
MAX_STEPS_S = (5e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5)  # coarse to fine


def _brain_actions(board: BoardParams, res) -> dict:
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
    return over, ev["release.clear"].t_s - board.scenario.contact_s


#: ngspice integrates this far past the behavioural release (relative): both sides then stop
#: once the release time is decided, as the race does.
STOP_MARGIN = 2e-3


def _race(quick: bool) -> dict:
    from reflexsim.race import run_path

    board = BoardParams()
    reps = 3 if quick else 20
    t0 = time.perf_counter()
    for _ in range(reps):
        _, _, res = run_path(board, "reflex")  # the reflex run, up to its release
    t_beh = (time.perf_counter() - t0) / reps
    over, rel_b = _brain_actions(board, res)
    over["tb_stop_s"] = (rel_b + board.scenario.contact_s) * (1.0 + STOP_MARGIN)
    tried = []
    chosen = None
    for step in (MAX_STEPS_S[-2:-1] if quick else MAX_STEPS_S):
        tr, analysis, wall = run_cli_timed(render("reflex_board", board,
                                                  {**over, "tb_max_step": step}),
                                           "reflex_board.cir")
        rel_s = spice_board_times(board, tr)["release"] - board.scenario.contact_s
        err = abs(rel_s - rel_b) / rel_b
        tried.append({"max_step_s": step, "release_rel_error": err, "analysis_s": analysis,
                      "wall_s": wall})
        if err <= ACCURACY:
            chosen = tried[-1]
            break
    out = {"race_behavioural_s": t_beh, "race_release_behavioural_s": rel_b,
           "race_ngspice_steps_tried": tried}
    if chosen is None:
        out["race_ngspice_reached_accuracy"] = False
        return out
    out.update({
        "race_ngspice_reached_accuracy": True,
        "race_ngspice_max_step_s": chosen["max_step_s"],
        "race_ngspice_analysis_s": chosen["analysis_s"],
        "race_ngspice_wall_s": chosen["wall_s"],
        "race_release_rel_error": chosen["release_rel_error"],
        "race_speed_ratio_analysis": chosen["analysis_s"] / t_beh,
        "race_speed_ratio_wall": chosen["wall_s"] / t_beh,
    })
    return out


def _sweep(quick: bool) -> dict:
    from reflexsim.vector import reflex_batch

    n = 20 if quick else SWEEP_POINTS
    rng = np.random.default_rng(SEED)
    r = 10 ** rng.uniform(3.0, 6.0, n)       # 1 kΩ – 1 MΩ
    c = 10 ** rng.uniform(-9.0, -5.0, n)     # 1 nF – 10 µF
    base = BoardParams()
    vcc = base.timer555.supply_v
    reps = 3
    t0 = time.perf_counter()
    for _ in range(reps):
        out = reflex_batch(base, {"timer555.r_timing_ohm": r, "timer555.c_timing_f": c}, n=n)
    t_beh = (time.perf_counter() - t0) / reps
    width_b = np.asarray(out["pulse_width_s"], dtype=float)
    analysis = wall = 0.0
    width_s = np.empty(n)
    for k, (ri, ci, wi) in enumerate(zip(r, c, width_b, strict=True)):
        b = with_value(with_value(base, "timer555.r_timing_ohm", float(ri)),
                       "timer555.c_timing_f", float(ci))
        stop = 1.5 * wi
        text = render("ne555", b, {
            "tb_trig_on": 0.01 * wi, "tb_trig_off": 0.02 * wi, "tb_trig2_on": 10 * stop,
            "tb_trig2_off": 11 * stop, "tb_rst_on": 20 * stop, "tb_rst_off": 21 * stop,
            "tb_stop": stop, "tb_max_step": wi / 200, "tb_edge": min(10e-9, 1e-3 * wi)})
        tr, a, w = run_cli_timed(text, "ne555.cir")
        analysis += a
        wall += w
        width_s[k] = (crossing_time(tr.t_s, tr["out"], vcc / 2, False)
                      - crossing_time(tr.t_s, tr["out"], vcc / 2, True))
    err = np.abs(width_s - width_b) / width_b
    return {
        "sweep_points": n,
        "sweep_vector_s": t_beh,
        "sweep_ngspice_analysis_s": analysis,
        "sweep_ngspice_wall_s": wall,
        "sweep_speed_ratio_analysis": analysis / max(t_beh, 1e-9),
        "sweep_speed_ratio_wall": wall / max(t_beh, 1e-9),
        "sweep_max_rel_error": float(np.max(err)) if np.all(np.isfinite(err)) else math.inf,
    }


def run(quick: bool) -> dict:
    """Both measurements (``quick``: fewer repetitions, one ngspice step, 20 sweep points)."""
    return {**_race(quick), **_sweep(quick)}
