"""Monte Carlo throughput (variants per second) and its growth with N."""

from __future__ import annotations

import time

from reflexsim.montecarlo import run_montecarlo
from reflexsim.params import BoardParams

SIZES = (1_000, 10_000, 100_000, 1_000_000)


def _best_of(fn, n: int) -> float:
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def run(quick: bool = False) -> dict:
    reps = 2 if quick else 5
    board = BoardParams()
    run_montecarlo(board, 1000, seed=0)  # warm imports
    out: dict = {}
    sizes = SIZES[:3] if quick else SIZES
    for n in sizes:
        wall = _best_of(lambda n=n: run_montecarlo(board, n, seed=0), reps)
        out[f"n{n}"] = {"wall_s": wall, "variants_per_s": n / wall}
    wall2 = _best_of(lambda: run_montecarlo(board, sizes[-1], seed=0, jobs=2), max(1, reps // 2))
    out[f"n{sizes[-1]}_jobs2"] = {"wall_s": wall2, "variants_per_s": sizes[-1] / wall2}
    out["variants_per_s_n10000"] = out["n10000"]["variants_per_s"]
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=2))
