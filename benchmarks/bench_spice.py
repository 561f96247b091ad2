"""Behavioural engine against ngspice at equal accuracy: the reflex path, whole processes, a
555 sweep.

How the comparison is made (one run on this machine):

- reference: ngspice runs ``netlists/reflex_board.cir`` once at tight settings
  (:data:`REFERENCE`); its release time (contact to the gap's clearance crossing) is the one
  every looser run must reproduce within :data:`ACCURACY` (1e-4 relative);
- ngspice's loosest step: for each of a few settings (:data:`SETTINGS`: RELTOL, TSTEP as a
  fraction of the maximum step TMAX, the integration method and the truncation-error factor
  TRTOL) the maximum steps :data:`MAX_STEPS_S` are tried coarse to
  fine; the first that reaches the accuracy is that setting's loosest step. The setting whose
  loosest step has the shortest analysis time wins (ngspice at its own best);
- reflex path, in-process: the behavioural reflex run up to its release (median of
  repetitions, wall time, integration cache cleared before each: a cold run) against that
  winner's "Total analysis time" as ngspice reports it (process start-up and raw-file
  reading excluded). Both stop once the release is decided: the engine at its
  ``release.clear`` event, ngspice at ``tb_stop_s``, :data:`STOP_MARGIN` past it. Beside it,
  interleaved, the same cold run with the turn-on integrated as before (scipy's LSODA,
  ``_before_race.py``; scipy's import not timed) and a warm run (turn-on cached);
- whole process: ``reflexsim race --json`` (both paths, every figure) against ``ngspice -b``
  on the winner's netlist, each started :data:`PROCESS_REPEATS` times, shortest and median
  wall times; interleaved with them the race as before (``_before_race.py race --json``:
  LSODA, scipy imported, the brain run traced) and the floors of any Python process (the
  interpreter alone, and importing numpy); Python's compiled modules cached (as after an
  install), each command started once untimed first;
- 555 sweep: 200 (R, C) points, the vectorised engine (:func:`reflexsim.vector.reflex_batch`,
  the whole reflex path of every variant in one call) against ngspice's analysis times of the
  200 testbenches (summed), with the widths' worst relative disagreement.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from reflexsim.params import BoardParams, with_value
from reflexsim.spice import render
from reflexsim.spice.board_check import spice_board_times
from reflexsim.spice.metrics import crossing_time
from reflexsim.spice.runner import run_cli_timed

try:  # issue 11 moves the error classes into one module
    from reflexsim.errors import SpiceError
except ImportError:
    from reflexsim.spice.runner import SpiceError

SWEEP_POINTS = 200
SEED = 20240601  # the (R, C) points are drawn log-uniformly with this seed
ACCURACY = 1e-4  # release-time agreement the ngspice runs must reach against the reference
MAX_STEPS_S = (5e-2, 2e-2, 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4)  # coarse to fine
#: (label, RELTOL, TSTEP / TMAX, further options): the netlist's own (TSTEP = TMAX/10,
#: ngspice's default RELTOL 1e-3 and trapezoidal integration), TSTEP = TMAX (ngspice may start
#: with larger steps), a tighter RELTOL, Gear integration, and a looser local truncation
#: error (TRTOL 20 against the default 7: larger steps where the error estimate allows).
SETTINGS = (("netlist", 1e-3, 0.1, ""), ("tstep=tmax", 1e-3, 1.0, ""),
            ("reltol=1e-4", 1e-4, 0.1, ""), ("gear", 1e-3, 0.1, "method=gear"),
            ("trtol=20", 1e-3, 0.1, "trtol=20"))
#: The reference run: a 20 µs maximum step (a hundredth of the loosest steps that pass) and
#: RELTOL 1e-6, a thousand times tighter than ngspice's default.
REFERENCE = ("reference", 1e-6, 0.1, 2e-5)
#: Behavioural reflex runs timed (median) and ngspice/reflexsim processes started.
REPEATS, PROCESS_REPEATS = 21, 5
#: ngspice integrates this far past the behavioural release (relative): both sides then stop
#: once the release time is decided, as the race does.
STOP_MARGIN = 2e-3

_TRAN = re.compile(r"^\.tran .*$", re.MULTILINE | re.IGNORECASE)


def _brain_actions(board: BoardParams, res) -> tuple[dict, float]:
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


def _netlist(board: BoardParams, over: dict, reltol: float, tstep_frac: float,
             tmax: float, options: str = "") -> str:
    """``reflex_board.cir`` with the given RELTOL, TSTEP = ``tstep_frac``·TMAX and TMAX (and
    ``options``, further ``.options`` of this module's :data:`SETTINGS`)."""
    text = render("reflex_board", board, {**over, "tb_max_step": tmax})
    tran = f".options reltol={reltol:.6g} {options}\n" \
           f".tran {tstep_frac * tmax:.6g} {over['tb_stop_s']:.9g} 0 {tmax:.6g}"
    return _TRAN.sub(tran, text, count=1)


def _ngspice_release(board: BoardParams, text: str) -> tuple[float, float, float]:
    tr, analysis, wall = run_cli_timed(text, "reflex_board.cir")
    return spice_board_times(board, tr)["release"] - board.scenario.contact_s, analysis, wall


def _reflex_in_process(board: BoardParams, reps: int) -> tuple[float, float, float, object]:
    """Median wall time (s) of the behavioural reflex run, cold (integration cache cleared),
    cold with the turn-on integrated as before (scipy's LSODA, :mod:`_before_race`) and warm,
    interleaved, and the last result."""
    import _before_race

    from reflexsim import nonlinear
    from reflexsim.race import run_path

    clear = nonlinear.clear_cache
    run_path(board, "reflex")  # imports
    ours = nonlinear.set_integrator(_before_race.lsoda_integrate)
    run_path(board, "reflex")  # scipy's import, outside the timing (as before)
    cold, before, warm = [], [], []
    try:
        for _ in range(reps):
            nonlinear.set_integrator(_before_race.lsoda_integrate)
            t0 = time.perf_counter()
            run_path(board, "reflex")
            before.append(time.perf_counter() - t0)
            nonlinear.set_integrator(ours)
            t0 = time.perf_counter()
            _, _, res = run_path(board, "reflex")
            cold.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            run_path(board, "reflex")
            warm.append(time.perf_counter() - t0)
    finally:
        nonlinear.set_integrator(ours)
        clear()
    return statistics.median(cold), statistics.median(before), statistics.median(warm), res


def _processes(text: str, reps: int) -> dict:
    """``reflexsim race --json``, the same race as before (:mod:`_before_race`: scipy's LSODA
    turn-on, the brain run traced) and ``ngspice -b`` on ``text`` as whole processes, with
    the floors an interpreter sets (Python alone, Python importing numpy), each started
    ``reps`` times, interleaved (shortest and median wall times)."""
    exe = Path(sys.executable).with_name("reflexsim")
    cli = [str(exe)] if exe.exists() else [sys.executable, "-m", "reflexsim.cli"]
    before = [sys.executable, str(Path(__file__).with_name("_before_race.py"))]
    cmds = {"ngspice": [shutil.which("ngspice") or "ngspice", "-b", "reflex_board.cir"],
            "reflexsim_race": [*cli, "race", "--json"],
            "before_race": [*before, "race", "--json"],
            "python": [sys.executable, "-c", "pass"],
            "python_numpy": [sys.executable, "-c", "import numpy"],
            "reflexsim_race_no_bytecode": [*cli, "race", "--json"]}
    times: dict[str, list[float]] = {k: [] for k in cmds}
    with tempfile.TemporaryDirectory(prefix="bench-spice-") as tmp:
        (Path(tmp) / "reflex_board.cir").write_text(text, encoding="utf-8")
        # Python's compiled modules cached, as after any install (pip compiles them), in a
        # private cache warmed by one untimed start of each command; an environment that
        # forbids writing them (PYTHONDONTWRITEBYTECODE) compiles every module of the
        # package on each start, timed apart ("_no_bytecode").
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        envs = {k: env for k in cmds}
        envs["reflexsim_race_no_bytecode"] = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
        for k, cmd in cmds.items():  # warm-up: caches, and ngspice's files read once
            subprocess.run(cmd, cwd=tmp, env=envs[k], capture_output=True, check=True)
        for _ in range(reps):
            for k, cmd in cmds.items():
                t0 = time.perf_counter()
                subprocess.run(cmd, cwd=tmp, env=envs[k], capture_output=True, check=True)
                times[k].append(time.perf_counter() - t0)
    ng, rs, bf = (min(times[k]) for k in ("ngspice", "reflexsim_race", "before_race"))
    return {"process_ngspice_wall_s": ng,
            "process_ngspice_wall_median_s": statistics.median(times["ngspice"]),
            "process_reflexsim_race_wall_s": rs,
            "process_reflexsim_race_wall_median_s": statistics.median(times["reflexsim_race"]),
            "process_speed_ratio": ng / rs,
            "process_before_race_wall_s": bf,
            "process_before_race_wall_median_s": statistics.median(times["before_race"]),
            "process_speed_ratio_before": ng / bf,
            "process_speedup_vs_before": bf / rs,
            "process_reflexsim_race_no_bytecode_wall_s": min(times["reflexsim_race_no_bytecode"]),
            "process_python_wall_s": min(times["python"]),
            "process_python_numpy_wall_s": min(times["python_numpy"]),
            # the best any Python process importing numpy could do against ngspice -b
            "process_speed_ratio_numpy_floor": ng / min(times["python_numpy"])}


def _race(quick: bool) -> dict:
    board = BoardParams()
    t_cold, t_before, t_warm, res = _reflex_in_process(board, 3 if quick else REPEATS)
    over, rel_b = _brain_actions(board, res)
    over["tb_stop_s"] = (rel_b + board.scenario.contact_s) * (1.0 + STOP_MARGIN)
    label, reltol, frac, tmax = REFERENCE
    rel_ref, a_ref, _ = _ngspice_release(board, _netlist(board, over, reltol, frac,
                                                         5e-5 if quick else tmax))
    tried, winners = [], []
    for label, reltol, frac, options in (SETTINGS[:1] if quick else SETTINGS):
        for step in (MAX_STEPS_S[4:6] if quick else MAX_STEPS_S):
            text = _netlist(board, over, reltol, frac, step, options)
            row = {"setting": label, "reltol": reltol, "tstep_over_tmax": frac,
                   "options": options,
                   "max_step_s": step}
            try:
                rel_s, analysis, wall = _ngspice_release(board, text)
            except SpiceError as e:  # e.g. "timestep too small" at a coarse TSTEP
                tried.append({**row, "failed": str(e)})
                continue
            err = abs(rel_s - rel_ref) / rel_ref
            tried.append({**row, "release_rel_error": err, "analysis_s": analysis,
                          "wall_s": wall})
            if err <= ACCURACY:
                winners.append((analysis, tried[-1], text))
                break
    out = {"race_behavioural_s": t_cold, "race_behavioural_warm_s": t_warm,
           "race_behavioural_before_s": t_before,
           "race_release_behavioural_s": rel_b, "race_release_reference_s": rel_ref,
           "race_reference_analysis_s": a_ref,
           "race_behavioural_vs_reference_rel": abs(rel_b - rel_ref) / rel_ref,
           "race_ngspice_steps_tried": tried}
    if not winners:
        out["race_ngspice_reached_accuracy"] = False
        return out
    _, chosen, text = min(winners, key=lambda w: w[0])
    out.update({
        "race_ngspice_reached_accuracy": True,
        "race_ngspice_setting": chosen["setting"],
        "race_ngspice_reltol": chosen["reltol"],
        "race_ngspice_tstep_over_tmax": chosen["tstep_over_tmax"],
        "race_ngspice_options": chosen["options"],
        "race_ngspice_max_step_s": chosen["max_step_s"],
        "race_ngspice_analysis_s": chosen["analysis_s"],
        "race_ngspice_wall_s": chosen["wall_s"],
        "race_release_rel_error": chosen["release_rel_error"],
        "race_speed_ratio_analysis": chosen["analysis_s"] / t_cold,
        "race_speed_ratio_analysis_warm": chosen["analysis_s"] / t_warm,
        "race_speed_ratio_analysis_before": chosen["analysis_s"] / t_before,
        "race_speed_ratio_wall": chosen["wall_s"] / t_cold,
    })
    out.update(_processes(text, 2 if quick else PROCESS_REPEATS))
    out["goals_met"] = {"reflex_in_process_300x": out["race_speed_ratio_analysis"] >= 300.0,
                        "whole_process_3x": out["process_speed_ratio"] >= 3.0}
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
    """Every measurement (``quick``: fewer repetitions, two steps of one setting, 20 sweep
    points)."""
    return {**_race(quick), **_sweep(quick)}
