"""Behavioural race wall time against the code before issue 11, and cost over simulated time.

- race, both paths, no trace, in-process: :func:`reflexsim.race.run_race` of this checkout
  against the same call on the baseline commit :data:`BASELINE` (extracted with ``git
  archive`` into a temporary directory), each in its own subprocess, the two alternated for
  :data:`ROUNDS` rounds so that both see the same machine load; shortest and median times.
  This checkout is timed cold (the turn-on integration cache cleared before every race) and
  warm; the baseline has no such cache;
- with a trace: the same race recording every signal (this checkout only);
- per event: the cold race's time over the events both runs of the race simulate;
- cost growth: one board run (:func:`reflexsim.simulation.simulate`, whole duration) for simulated
  durations 0.5 → 20 s, hot (the object triggers the reflex and the brain) and cold (nothing
  happens): an exact event-driven engine costs the same however long the quiet stretch.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from dataclasses import replace
from pathlib import Path

from _timing import best_of

from reflexsim.params import BoardParams
from reflexsim.race import run_race
from reflexsim.simulation import simulate

DURATIONS_S = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
#: Main at the start of issue 11 (the "before" of its closing note).
BASELINE = "96d0e3f"
#: Rounds of (baseline, this checkout) subprocesses, and races timed in each.
ROUNDS, RACES_PER_ROUND = 3, 15
REPO = Path(__file__).resolve().parents[1]
#: The race's figures (motion speed-up, both release times) agree with the baseline's to
#: this (relative): a nanosecond on a second, the race's own slack on event times.
SAME_RESULT_RTOL = 1e-9

_WORKER = r"""
import json, sys, time
import reflexsim
from reflexsim.params import BoardParams
from reflexsim.race import run_race
try:
    from reflexsim.nonlinear import clear_cache
except ImportError:
    clear_cache = None
cold = sys.argv[2] == "cold"
n = int(sys.argv[1])
b = BoardParams()
r = run_race(b, record=False)  # imports, flow caches
times = []
for _ in range(n):
    if cold and clear_cache is not None:
        clear_cache()
    t = time.perf_counter()
    r = run_race(b, record=False)
    times.append(time.perf_counter() - t)
d = r.to_dict()
print(json.dumps({"times": times, "file": reflexsim.__file__,
                  "figures": [d["speedup_motion"], d["reflex"]["release_s"],
                              d["brain"]["release_s"]]}))
"""


#: Lean primitives, timed the same way in both trees: the motor's 3-state flow at the
#: bridge's forward drive (a crossing search over its three armed thresholds, and one
#: single-time evaluation) and a scalar RC flow (its closed-form crossing).
_PRIMITIVES = r"""
import json, sys, time
import numpy as np
import reflexsim
from reflexsim.linear import flow
from reflexsim.blocks import motor as mot
from reflexsim.params import BoardParams
from reflexsim.blocks import gripper as grp
p = BoardParams()
j = grp.shaft_inertia_kg_m2(p.gripper, p.motor)
tc = grp.shaft_coulomb_n_m(p.gripper, p.motor)
a, b = mot.motor_flow("source", 30.0, 0.5, 1, j, tc, p.motor)
m3 = flow(a, b)
x0 = np.zeros(3)  # at rest: the fingers start to open
th3 = [((0.0, 1.0, 0.0), 0.0, -1), ((0.0, 0.0, 1.0), 5.0, 1), ((0.0, 0.0, 1.0), 0.5, 1)]
s1 = flow([[-1.0 / 1e-6]], [5.0 / 1e-6])
th1 = [((1.0,), 2.5, 1)]
def per_call(fn, n):
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t) / n)
    return best
out = {
    "motor_first_crossing_us": 1e6 * per_call(lambda: m3.first_crossing(x0, th3, 0.0, 0.1),
                                               500),
    "motor_at1_us": 1e6 * per_call(lambda: m3.at1(x0, 1e-4), 2000),
    "scalar_first_crossing_us": 1e6 * per_call(
        lambda: s1.first_crossing(np.array([0.0]), th1, 0.0, 1.0), 2000),
    "crossing": m3.first_crossing(x0, th3, 0.0, 0.1),
}
print(json.dumps({"file": reflexsim.__file__, **out}))
"""


def _primitives(base: Path) -> dict:
    """Per-call times (µs) of the lean primitives, baseline and this checkout."""
    out = {}
    for label, tree in (("baseline", base), ("now", REPO)):
        env = dict(os.environ, PYTHONPATH=str(tree))
        res = json.loads(subprocess.run([sys.executable, "-c", _PRIMITIVES], env=env,
                                        cwd=tree, check=True, capture_output=True,
                                        text=True).stdout.strip().splitlines()[-1])
        for k in ("motor_first_crossing_us", "motor_at1_us", "scalar_first_crossing_us"):
            out[f"{k}_{label}"] = res[k]
        out[f"crossing_{label}"] = res["crossing"]
    t_b, t_n = out["crossing_baseline"][0], out["crossing_now"][0]
    out["crossings_agree_rel"] = abs(t_b - t_n) / t_b if math.isfinite(t_b) else 0.0
    return out


def _baseline_tree(tmp: str) -> Path | None:
    """The baseline commit's files in ``tmp`` (``None`` if git cannot produce them)."""
    archive = Path(tmp) / "base.tar"
    try:
        subprocess.run(["git", "-C", str(REPO), "archive", "-o", str(archive), BASELINE],
                       check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    dest = Path(tmp) / "base"
    dest.mkdir()
    with tarfile.open(archive) as tf:
        tf.extractall(dest, filter="data")
    return dest


def _worker(pythonpath: Path, n: int, mode: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(pythonpath))
    out = subprocess.run([sys.executable, "-c", _WORKER, str(n), mode], env=env, check=True,
                         cwd=pythonpath,  # "-c" puts the working directory first on sys.path
                         capture_output=True, text=True).stdout
    res = json.loads(out.strip().splitlines()[-1])
    if not Path(res["file"]).resolve().is_relative_to(pythonpath.resolve()):
        raise RuntimeError(f"worker imported {res['file']}, not the tree under {pythonpath}")
    return res


def _side_by_side(quick: bool) -> dict:
    rounds, n = (1, 3) if quick else (ROUNDS, RACES_PER_ROUND)
    with tempfile.TemporaryDirectory(prefix="bench-race-base-") as tmp:
        base = _baseline_tree(tmp)
        if base is None:
            return {"race_baseline_available": False}
        t = {"base": [], "cold": [], "warm": []}
        speedups = {}
        for _ in range(rounds):
            for label, tree, mode in (("base", base, "cold"), ("cold", REPO, "cold"),
                                      ("warm", REPO, "warm")):
                res = _worker(tree, n, mode)
                t[label] += res["times"]
                speedups[label] = res["figures"]
        prims = _primitives(base)
    diff = max(abs(a - b) / abs(b) for a, b in zip(speedups["cold"], speedups["base"],
                                                   strict=True))
    best = {k: min(v) for k, v in t.items()}
    med = {k: statistics.median(v) for k, v in t.items()}
    return {
        "primitives": prims,
        "race_baseline_commit": BASELINE,
        "race_baseline_wall_s": best["base"], "race_baseline_wall_median_s": med["base"],
        "race_wall_s_no_trace": best["cold"], "race_wall_median_s_no_trace": med["cold"],
        "race_wall_s_no_trace_warm": best["warm"],
        "race_speedup_vs_baseline": best["base"] / best["cold"],
        "race_speedup_vs_baseline_median": med["base"] / med["cold"],
        "race_speedup_vs_baseline_warm": best["base"] / best["warm"],
        "race_figures_rel_diff_vs_baseline": diff,
        "race_same_result_as_baseline": diff <= SAME_RESULT_RTOL,
        "goals_met": {"race_30x_vs_baseline": best["base"] / best["cold"] >= 30.0},
    }


def _events_per_race() -> int:
    from reflexsim.race import run_path

    board = BoardParams()
    return sum(len(run_path(board, path)[2].events) for path in ("reflex", "brain"))


#: Repetitions of a cold hold per repetition of a hot one (a cold hold costs 1/60 of it).
COLD_REPS_FACTOR = 10


def run(quick: bool = False) -> dict:
    reps = 2 if quick else 5
    board = BoardParams()
    out = _side_by_side(quick)

    out["race_wall_s_with_trace"] = best_of(lambda: run_race(board), reps)
    out["race_events"] = _events_per_race()
    if "race_wall_s_no_trace" in out:
        out["race_wall_per_event_us"] = 1e6 * out["race_wall_s_no_trace"] / out["race_events"]
    growth = {}
    for d in DURATIONS_S:
        p = replace(board, scenario=replace(board.scenario, duration_s=d))
        for label, q in (("hot", p), ("cold", replace(p, scenario=replace(
                p.scenario, object_temp_c=p.scenario.ambient_c)))):
            res = simulate(q, record=False, until="duration")
            growth[f"{label}_{d:g}s"] = {
                # A cold hold is one event (0.5 ms): more repetitions, so its best time is
                # not one scheduler hiccup.
                "wall_s": best_of(lambda q=q: simulate(q, record=False, until="duration"),
                                  reps if label == "hot" else COLD_REPS_FACTOR * reps),
                "events": len(res.events),
            }
    out["cost_growth"] = growth
    cold = [growth[f"cold_{d:g}s"]["wall_s"] for d in DURATIONS_S]
    out["cold_20s_over_2s"] = growth["cold_20s"]["wall_s"] / growth["cold_2s"]["wall_s"]
    out["cold_20s_over_0.5s"] = growth["cold_20s"]["wall_s"] / growth["cold_0.5s"]["wall_s"]
    out["hot_20s_over_0.5s"] = growth["hot_20s"]["wall_s"] / growth["hot_0.5s"]["wall_s"]
    out["hot_20s_over_2s"] = growth["hot_20s"]["wall_s"] / growth["hot_2s"]["wall_s"]
    out["cold_min_max_wall_s"] = (min(cold), max(cold))
    return out
