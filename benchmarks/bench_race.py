"""Behavioural race wall time and the cost-growth curve over simulated duration."""

from __future__ import annotations

from dataclasses import replace

from _timing import best_of

from reflexsim.params import BoardParams
from reflexsim.race import run_race
from reflexsim.simulate import simulate

DURATIONS_S = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0)



def run(quick: bool = False) -> dict:
    reps = 2 if quick else 5
    board = BoardParams()
    run_race(board, record=False)  # warm caches and imports
    out = {
        "race_wall_s_no_trace": best_of(lambda: run_race(board, record=False), reps),
        "race_wall_s_with_trace": best_of(lambda: run_race(board), reps),
    }
    growth = {}
    for d in DURATIONS_S:
        p = replace(board, scenario=replace(board.scenario, duration_s=d))
        for label, q in (("hot", p), ("cold", replace(p, scenario=replace(
                p.scenario, object_temp_c=p.scenario.ambient_c)))):
            res = simulate(q, record=False, until="duration")
            growth[f"{label}_{d:g}s"] = {
                "wall_s": best_of(lambda q=q: simulate(q, record=False, until="duration"), reps),
                "events": len(res.events),
            }
    out["cost_growth"] = growth
    cold = [growth[f"cold_{d:g}s"]["wall_s"] for d in DURATIONS_S]
    out["cold_20s_over_2s"] = growth["cold_20s"]["wall_s"] / growth["cold_2s"]["wall_s"]
    out["cold_min_max_wall_s"] = (min(cold), max(cold))
    return out
