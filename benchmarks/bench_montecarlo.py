"""Monte Carlo throughput (variants per second, release time included), its growth with N,
the vectorised engine against the scalar one, and the ratio against ngspice per variant."""

from __future__ import annotations

import os
import time

import numpy as np
from _timing import best_of

from reflexsim.montecarlo import run_montecarlo
from reflexsim.params import BoardParams

SIZES = (1_000, 3_000, 10_000, 30_000, 100_000)
#: Issue 6 goal: at least this many variants per second at N = 10,000.
GOAL_VARIANTS_PER_S = 2_000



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
    t_scalar = _scalar_engine_s(board, 3 if quick else 10)
    out["scalar_engine_s_per_variant"] = t_scalar
    out["speedup_vs_scalar_engine"] = t_scalar * out["variants_per_s_n10000"]
    spice = _ngspice_per_variant(board)
    out.update(spice)
    if "ngspice_s_per_variant" in spice:
        out["speedup_vs_ngspice"] = spice["ngspice_s_per_variant"] * out["variants_per_s_n10000"]
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=2))
