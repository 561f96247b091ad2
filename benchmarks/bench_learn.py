"""Learning package: wall times and the goals of issue 7 measured over seeds.

- ``learn_30_configs_s``: one ``reflexsim learn --configs 30`` run (goal: ≤ 60 s);
- ``heatmap_s``: one 15×15 thought experiment with a trained detector, fastest and median of
  the seeds' (goal: ≤ 2 s);
- over seeds 0–9 (the goal seeds) and 10–19 (a check that nothing was tuned to the first ten;
  1 seed when quick): ``latter_half_perfect`` per seed and how many seeds reach 14 of 15 (goal:
  ≥ 8 of 10); heatmap IoU and on/off means per seed and how many seeds have IoU ≥ 0.6 with
  ``off_mean < on_mean`` (goal: ≥ 8 of 10). ``goals_met`` gives the verdicts.
"""

from __future__ import annotations

import statistics
import time

from reflexsim.learn.cli import evaluate_heatmap, train
from reflexsim.learn.heatmap import first_cutout, thought_experiment
from reflexsim.learn.scenes import generate_scene

CONFIGS = 30
LATTER_GOAL = 14
IOU_GOAL = 0.6
SEEDS_GOAL = 8  # of 10
LEARN_S_GOAL = 60.0
HEATMAP_S_GOAL = 2.0


def _seed_block(seeds, out: dict, key: str, timing: dict) -> tuple[int, int]:
    perfect, ious, ons, offs = [], [], [], []
    for seed in seeds:
        t0 = time.perf_counter()
        learned, detector = train(seed, CONFIGS, progress=False)
        timing["learn"].append(time.perf_counter() - t0)
        perfect.append(learned.latter_half_perfect)
        scene, _, score, cutout = evaluate_heatmap(learned, detector, seed)
        t0 = time.perf_counter()
        thought_experiment(detector, scene.image, cutout)
        timing["heatmap"].append(time.perf_counter() - t0)
        ious.append(round(score["iou"], 3))
        ons.append(round(score["on_mean"], 3))
        offs.append(round(score["off_mean"], 3))
    n_latter = sum(p >= LATTER_GOAL for p in perfect)
    n_heat = sum(i >= IOU_GOAL and f < o for i, o, f in zip(ious, ons, offs, strict=True))
    out[f"latter_half_perfect_{key}"] = perfect
    out[f"seeds_latter_half_ge_14_{key}"] = f"{n_latter}/{len(perfect)}"
    out[f"heatmap_iou_{key}"] = ious
    out[f"heatmap_on_mean_{key}"] = ons
    out[f"heatmap_off_mean_{key}"] = offs
    out[f"seeds_heatmap_ok_{key}"] = f"{n_heat}/{len(ious)}"
    return n_latter, n_heat


def run(quick: bool) -> dict:
    out: dict = {}
    timing: dict = {"learn": [], "heatmap": []}
    goal_seeds = range(1) if quick else range(10)
    n_latter, n_heat = _seed_block(goal_seeds, out, "seed_0" if quick else "seeds_0_9", timing)
    if not quick:
        c_latter, c_heat = _seed_block(range(10, 20), out, "seeds_10_19", timing)
    out["learn_30_configs_s"] = round(min(timing["learn"]), 2)
    out["learn_30_configs_max_s"] = round(max(timing["learn"]), 2)
    out["learn_30_configs_median_s"] = round(statistics.median(timing["learn"]), 2)
    out["heatmap_s"] = round(min(timing["heatmap"]), 3)
    out["heatmap_median_s"] = round(statistics.median(timing["heatmap"]), 3)
    out["heatmap_max_s"] = round(max(timing["heatmap"]), 3)
    out["cutout_px"] = int(first_cutout(generate_scene(0).image).shape[0])
    if quick:  # one seed: the verdicts say whether that seed meets the per-seed goals
        goals = {"learn_30_configs_le_60s": max(timing["learn"]) <= LEARN_S_GOAL,
                 "heatmap_le_2s": statistics.median(timing["heatmap"]) <= HEATMAP_S_GOAL,
                 "seed_0_latter_half_ge_14": n_latter == 1, "seed_0_heatmap_ok": n_heat == 1}
        out["goals_met"] = goals
        return out
    goals = {
        "learn_30_configs_le_60s": max(timing["learn"]) <= LEARN_S_GOAL,
        # the median: a single heatmap is short enough to be slowed by any other process
        "heatmap_le_2s": statistics.median(timing["heatmap"]) <= HEATMAP_S_GOAL,
        "latter_half_ge_14_on_8_of_10_seeds": n_latter >= SEEDS_GOAL,
        "heatmap_iou_ge_0.6_on_8_of_10_seeds": n_heat >= SEEDS_GOAL,
        "check_seeds_10_19_latter_half": c_latter >= SEEDS_GOAL,
        "check_seeds_10_19_heatmap": c_heat >= SEEDS_GOAL,
    }
    out["goals_met"] = goals
    return out
