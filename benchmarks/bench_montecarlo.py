"""Monte Carlo throughput (variants per second, release time included), its growth with N,
the trip-temperature + pulse-width-only mode, the start-up (imports, first call) on its own,
the code before issue 11 side by side, the vectorised engine against the scalar one, and the
ratio against ngspice per variant.

Rates are steady state (imports done, caches warm, best of several runs on a shared
machine); the start-up is measured in a fresh interpreter and reported separately.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _timing import best_of

from reflexsim.montecarlo import run_montecarlo
from reflexsim.params import BoardParams

SIZES = (1_000, 3_000, 10_000, 30_000, 100_000)
#: Issue 6 goal: at least this many variants per second at N = 10,000.
GOAL_VARIANTS_PER_S = 2_000
#: Issue 11 goals at N = 100,000: with release times, and trip temperature + pulse width only.
GOAL_RELEASE_PER_S_N100000 = 100_000
GOAL_TRIP_PULSE_PER_S_N100000 = 1_000_000
#: The code before issue 11 (main at the start of the round), timed side by side.
BASELINE_COMMIT = "96d0e3f"
ROOT = Path(__file__).resolve().parent.parent
TRIP_PULSE = ("trip", "pulse")

#: Run in a fresh interpreter: import time, first call, then steady-state rates (JSON).
_PROBE = """
import json, sys, time
t0 = time.perf_counter()
from reflexsim.montecarlo import run_montecarlo
from reflexsim.params import BoardParams
t1 = time.perf_counter()
kw = {} if sys.argv[1] == "release" else {"outputs": ("trip", "pulse")}
run_montecarlo(BoardParams(), 2048, seed=0, **kw)
t2 = time.perf_counter()
n, reps = int(sys.argv[2]), int(sys.argv[3])
best = float("inf")
for _ in range(reps):
    t = time.perf_counter()
    run_montecarlo(BoardParams(), n, seed=0, **kw)
    best = min(best, time.perf_counter() - t)
import reflexsim
print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1, "wall_s": best,
                  "module": reflexsim.__file__}))
"""


def _probe(mode: str, n: int, reps: int, pythonpath: str | None = None) -> dict:
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    out = subprocess.run([sys.executable, "-c", _PROBE, mode, str(n), str(reps)], env=env,
                         capture_output=True, text=True, check=True, timeout=600,
                         cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def _before(n: int, reps: int) -> dict:
    """The same Monte Carlo (release times) with the code of :data:`BASELINE_COMMIT`, from
    ``git archive`` into a temporary folder, in a subprocess."""
    with tempfile.TemporaryDirectory(prefix="reflexsim-base-") as tmp:
        try:
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE_COMMIT],
                                     capture_output=True, check=True, timeout=120).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True, timeout=120)
            res = _probe("release", n, reps, pythonpath=tmp)
            if not res["module"].startswith(tmp):
                return {"unavailable": f"the baseline did not import ({res['module']})"}
            return res
        except (OSError, subprocess.SubprocessError, ValueError) as exc:
            return {"unavailable": f"{type(exc).__name__}: {exc}"}


def _minimal_trip_pulse(board: BoardParams, n: int) -> None:
    """The issue's reference: the least numpy that gives trip temperature and pulse width from
    seven normal draws (no validation, no result object, one array each)."""
    rng = np.random.default_rng(0)
    tp, cp, t5 = board.thermistor, board.comparator, board.timer555
    z = rng.standard_normal((7, n)) * (np.array([0.01, 0.01, 0.01, 5e-3, 0.002, 0.05, 0.1])
                                       / 3.0)[:, None]
    r25, beta, rf = tp.r25_ohm * (1 + z[0]), tp.beta_k * (1 + z[1]), tp.r_fixed_ohm * (1 + z[2])
    v = board.supply.logic_v
    vt = (cp.pot_ratio + z[4]) * v + cp.offset_v + z[3]
    g = (vt * (1 / rf + 1 / tp.adc_input_ohm) - cp.bias_current_a) / (v - vt)
    _ = 1 / (1 / 298.15 + np.log(1 / (g * r25)) / beta) - 273.15
    _ = np.log(3.0) * t5.r_timing_ohm * (1 + z[5]) * t5.c_timing_f * (1 + z[6])


def _scalar_engine_s(board: BoardParams, reps: int) -> float:
    """Wall time (s) of one reflex run of the scalar engine up to its release (no trace): the
    figure the vectorised engine gives per variant."""
    from reflexsim.race import run_path

    return best_of(lambda: run_path(board, "reflex"), reps)


def _ngspice_per_variant(board: BoardParams) -> dict:
    """One whole-board transient in ngspice (the reflex only: the brain's actions scheduled
    after the run), with its release time against the vectorised engine's."""
    try:
        from reflexsim.spice import render, run_cli
        from reflexsim.spice.board_check import spice_board_times
        from reflexsim.vector import reflex_batch
    except ImportError as exc:  # pragma: no cover - depends on the tree
        return {"ngspice": f"unavailable: {exc}"}
    over = {"tb_brain_open_s": 1e3, "tb_reset_low_s": 1e3, "tb_reset_high_s": 1.001e3}
    try:
        text = render("reflex_board", board, over)
        t0 = time.perf_counter()
        tr = run_cli(text, "reflex_board.cir")
        wall = time.perf_counter() - t0
        rel_s = spice_board_times(board, tr)["release"]
    except Exception as exc:  # noqa: BLE001 - report, do not fail the benchmark run
        return {"ngspice": f"failed: {type(exc).__name__}: {exc}"}
    rel_v = float(reflex_batch(board)["t_release_s"][0])
    return {"ngspice_s_per_variant": wall, "ngspice_release_s": rel_s,
            "vector_release_s": rel_v,
            "ngspice_vs_vector_release_rel": abs(rel_s - rel_v) / rel_v}


def run(quick: bool = False) -> dict:
    reps = 1 if quick else 3
    board = BoardParams()
    run_montecarlo(board, 1000, seed=0)  # warm imports and caches
    run_montecarlo(board, 1000, seed=0, outputs=TRIP_PULSE)
    out: dict = {"cores": os.cpu_count()}
    sizes = SIZES[:3] if quick else SIZES
    for n in sizes:
        wall = best_of(lambda n=n: run_montecarlo(board, n, seed=0), reps)
        out[f"n{n}"] = {"wall_s": wall, "variants_per_s": n / wall}
    for jobs in (2, 0):
        wall = best_of(lambda j=jobs: run_montecarlo(board, 10_000, seed=0, jobs=j), reps)
        out[f"n10000_jobs{jobs or 'all'}"] = {"wall_s": wall, "variants_per_s": 10_000 / wall}
    # Cost growth: log-log slope of wall time against N (1 = linear).
    ns = np.array(sizes, dtype=float)
    walls = np.array([out[f"n{n}"]["wall_s"] for n in sizes])
    out["wall_vs_n_loglog_slope"] = float(np.polyfit(np.log(ns), np.log(walls), 1)[0])
    out["variants_per_s_n10000"] = out["n10000"]["variants_per_s"]
    out["goal_variants_per_s"] = GOAL_VARIANTS_PER_S
    out["meets_goal"] = out["variants_per_s_n10000"] >= GOAL_VARIANTS_PER_S
    # Issue 11: N = 100,000 with release times, and trip temperature + pulse width only.
    n_big = 100_000
    if "n100000" in out:
        rel = out["n100000"]["variants_per_s"]
    else:
        rel = n_big / best_of(lambda: run_montecarlo(board, n_big, seed=0), reps)
    trip = n_big / best_of(lambda: run_montecarlo(board, n_big, seed=0, outputs=TRIP_PULSE),
                           2 * reps + 1)
    minimal = n_big / best_of(lambda: _minimal_trip_pulse(board, n_big), 2 * reps + 1)
    out["variants_per_s_n100000"] = rel
    out["trip_pulse_only_variants_per_s_n100000"] = trip
    out["minimal_numpy_trip_pulse_per_s_n100000"] = minimal
    out["trip_pulse_only_vs_minimal_numpy"] = trip / minimal
    out["goal_release_per_s_n100000"] = GOAL_RELEASE_PER_S_N100000
    out["goal_trip_pulse_per_s_n100000"] = GOAL_TRIP_PULSE_PER_S_N100000
    # Start-up on its own, in fresh interpreters (not in the rates above).
    for mode in ("release", "trip_pulse"):
        p = _probe(mode, 10_000, 1)
        out[f"startup_{mode}"] = {"import_s": p["import_s"], "first_call_s": p["first_call_s"]}
    # The code before issue 11, side by side (same machine, same minute).
    before = _before(n_big if not quick else 10_000, 1 if quick else 2)
    n_b = n_big if not quick else 10_000
    if "wall_s" in before:
        out["before"] = {"commit": BASELINE_COMMIT, "n": n_b,
                         "variants_per_s": n_b / before["wall_s"],
                         "import_s": before["import_s"],
                         "first_call_s": before["first_call_s"]}
        now = out["variants_per_s_n100000"] if not quick else out["variants_per_s_n10000"]
        out["speedup_vs_before"] = now * before["wall_s"] / n_b
    else:
        out["before"] = before
    out["goals_met"] = {
        "release_100k_per_s_at_n100000": rel >= GOAL_RELEASE_PER_S_N100000,
        "trip_pulse_1m_per_s_at_n100000": trip >= GOAL_TRIP_PULSE_PER_S_N100000,
    }
    t_scalar = _scalar_engine_s(board, 3 if quick else 10)
    out["scalar_engine_s_per_variant"] = t_scalar
    out["speedup_vs_scalar_engine"] = t_scalar * out["variants_per_s_n10000"]
    spice = _ngspice_per_variant(board)
    out.update(spice)
    if "ngspice_s_per_variant" in spice:
        out["speedup_vs_ngspice"] = spice["ngspice_s_per_variant"] * out["variants_per_s_n10000"]
    return out


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(run(), indent=2))
