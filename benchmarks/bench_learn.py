"""Learning package: wall times and the goals of issue 15 measured over seed sets.

- ``learn_30_configs_s``: one 30-configuration run of Algorithm 1 (fastest, median, max);
- ``heatmap_s``: one 15×15 thought experiment from a loaded model (``heatmap --model``):
  median of the seeds' (goal: ≤ 2 s);
- per seed set (``seeds_0_9`` were used while choosing the settings; ``seeds_10_19`` and
  ``seeds_20_29`` were not; 1 seed when quick):
  ``latter_half_perfect`` per seed and how many reach 14 of 15 (goal: ≥ 9 of 10);
  heatmap IoU and hot/other plate means and how many have IoU ≥ 0.7 with
  ``off_mean < on_mean`` (goal: ≥ 9 of 10); the learned boundary minus the board's simulated
  trip temperature at the grasp duration, and how many are within 5 K (goal: all);
  the agreement with the board on held-out grasps.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from reflexsim.learn.classifier import ThinDetector
from reflexsim.learn.evaluate import agreement, held_out_scenes, learned_boundary_c
from reflexsim.learn.experiments import evaluate_heatmap, train
from reflexsim.learn.pain import PainSensor

CONFIGS = 30
LATTER_GOAL = 14
IOU_GOAL = 0.7
BOUNDARY_GOAL_K = 5.0
SEEDS_GOAL = 9  # of 10
HEATMAP_S_GOAL = 2.0


def _seed_block(seeds, out: dict, key: str, timing: dict, sensor: PainSensor) -> dict:
    perfect, ious, ons, offs, edges, agree = [], [], [], [], [], []
    truth = sensor.boundary_c()
    held, probes = held_out_scenes(40), held_out_scenes(8, 1000)
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            t0 = time.perf_counter()
            learned, detector = train(seed, CONFIGS, sensor=sensor, progress=False)
            timing["learn"].append(time.perf_counter() - t0)
            model = detector.save(Path(tmp) / f"m{seed}.npz")
            perfect.append(learned.latter_half_perfect)
            t0 = time.perf_counter()
            _, _, score, _ = evaluate_heatmap(ThinDetector.load(model), seed, sensor)
            timing["heatmap"].append(time.perf_counter() - t0)
            ious.append(round(score["iou"], 3))
            ons.append(round(score["on_mean"], 3))
            offs.append(round(score["off_mean"], 3))
            edge = learned_boundary_c(detector, probes)
            edges.append(None if edge is None else round(edge - truth, 2))
            agree.append(round(agreement(detector, sensor, held)[0], 3))
    n_latter = sum(p >= LATTER_GOAL for p in perfect)
    n_heat = sum(i >= IOU_GOAL and f < o for i, o, f in zip(ious, ons, offs, strict=True))
    n_edge = sum(e is not None and abs(e) <= BOUNDARY_GOAL_K for e in edges)
    out[f"latter_half_perfect_{key}"] = perfect
    out[f"seeds_latter_half_ge_14_{key}"] = f"{n_latter}/{len(perfect)}"
    out[f"heatmap_iou_{key}"] = ious
    out[f"heatmap_on_mean_{key}"] = ons
    out[f"heatmap_off_mean_{key}"] = offs
    out[f"seeds_heatmap_ok_{key}"] = f"{n_heat}/{len(ious)}"
    out[f"boundary_error_k_{key}"] = edges
    out[f"seeds_boundary_within_5k_{key}"] = f"{n_edge}/{len(edges)}"
    out[f"agreement_{key}"] = agree
    return {"latter": n_latter, "heat": n_heat, "edge": n_edge, "n": len(perfect)}


def run(quick: bool) -> dict:
    sensor = PainSensor()
    out: dict = {"board_boundary_c": round(sensor.boundary_c(), 3), "grasp_s": sensor.grasp_s}
    timing: dict = {"learn": [], "heatmap": []}
    blocks = {"seed_10": range(10, 11)} if quick else {
        "seeds_0_9": range(10), "seeds_10_19": range(10, 20), "seeds_20_29": range(20, 30)}
    verdicts = {}
    for key, seeds in blocks.items():
        v = _seed_block(seeds, out, key, timing, sensor)
        need = SEEDS_GOAL * v["n"] // 10
        verdicts[f"{key}_latter_half_ge_14_on_9_of_10"] = v["latter"] >= need
        verdicts[f"{key}_heatmap_iou_ge_0.7_on_9_of_10"] = v["heat"] >= need
        verdicts[f"{key}_boundary_within_5k"] = v["edge"] == v["n"]
    out["learn_30_configs_s"] = round(min(timing["learn"]), 2)
    out["learn_30_configs_median_s"] = round(statistics.median(timing["learn"]), 2)
    out["learn_30_configs_max_s"] = round(max(timing["learn"]), 2)
    out["heatmap_s"] = round(min(timing["heatmap"]), 3)
    out["heatmap_median_s"] = round(statistics.median(timing["heatmap"]), 3)
    out["heatmap_max_s"] = round(max(timing["heatmap"]), 3)
    # the median: a single heatmap is short enough to be slowed by any other process
    verdicts["heatmap_from_model_le_2s"] = statistics.median(timing["heatmap"]) <= HEATMAP_S_GOAL
    out["goals_met"] = verdicts
    return out
