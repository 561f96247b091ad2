"""Learning package: wall times and the goals of issue 7 measured over seeds.

- ``learn_30_configs_s``: one ``reflexsim learn --configs 30`` run (goal: ≤ 60 s);
- ``heatmap_s``: one 15×15 thought experiment with a trained detector (goal: ≤ 2 s);
- over seeds 0–9 (1 seed when quick): ``latter_half_perfect`` per seed and how many seeds
  reach 14 of 15 (goal: ≥ 8 of 10); heatmap IoU and on/off means per seed and how many seeds
  have IoU ≥ 0.6 with ``off_mean < on_mean`` (goal: ≥ 8 of 10).
"""

from __future__ import annotations

import time

from reflexsim.learn.cli import evaluate_heatmap, train
from reflexsim.learn.heatmap import first_cutout, thought_experiment
from reflexsim.learn.scenes import generate_scene

CONFIGS = 30
LATTER_GOAL = 14
IOU_GOAL = 0.6


def run(quick: bool) -> dict:
    seeds = range(1) if quick else range(10)
    out: dict = {}
    perfect, ious, ons, offs, times = [], [], [], [], []
    heat_s = None
    for seed in seeds:
        t0 = time.perf_counter()
        learned, detector = train(seed, CONFIGS, progress=False)
        times.append(time.perf_counter() - t0)
        perfect.append(learned.latter_half_perfect)
        scene, _, score, cutout = evaluate_heatmap(learned, detector, seed)
        if heat_s is None:
            t0 = time.perf_counter()
            thought_experiment(detector, scene.image, cutout)
            heat_s = time.perf_counter() - t0
        ious.append(round(score["iou"], 3))
        ons.append(round(score["on_mean"], 3))
        offs.append(round(score["off_mean"], 3))
    out["learn_30_configs_s"] = round(min(times), 2)
    out["learn_30_configs_max_s"] = round(max(times), 2)
    out["heatmap_s"] = round(heat_s, 3)
    out["cutout_px"] = int(first_cutout(generate_scene(0).image).shape[0])
    out["latter_half_perfect"] = perfect
    out["seeds_latter_half_ge_14"] = f"{sum(p >= LATTER_GOAL for p in perfect)}/{len(perfect)}"
    out["heatmap_iou"] = ious
    out["heatmap_on_mean"] = ons
    out["heatmap_off_mean"] = offs
    ok = sum(i >= IOU_GOAL and f < o for i, o, f in zip(ious, ons, offs, strict=True))
    out["seeds_heatmap_ok"] = f"{ok}/{len(ious)}"
    return out
