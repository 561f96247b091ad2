"""Learning package: wall times and the goals of issue 15 measured over seed sets.

- ``learn_30_configs_s``: one 30-configuration run of Algorithm 1 (fastest, median, max);
- ``heatmap_s``: one 15×15 thought experiment from a loaded model (``heatmap --model``):
  median of the seeds' (goal: ≤ 2 s);
- per seed set (``seeds_0_9`` were used while choosing the settings; ``seeds_100_109`` and
  ``seeds_1000_1009`` were not; 1 seed when quick):
  ``latter_half_perfect`` per seed and how many reach 14 of 15 (goal: ≥ 9 of 10);
  heatmap IoU and hot/other plate means and how many have IoU ≥ 0.7 with
  ``off_mean < on_mean`` (goal: ≥ 9 of 10); the learned boundary minus the board's simulated
  trip temperature at the grasp duration, and how many are within 5 K (goal: all) and
  within 1 K (what the ideal references below ask for); the agreement with the board on
  held-out grasps;
- per seed set, what the goals ask of any detector (ideal references, no training): the IoU of
  :class:`~reflexsim.learn.evaluate.IdealDetector` on the same test scene and how many reach
  the heatmap goal; the test scene's plate nearest the board's boundary (K from it) and how
  many test scenes have one within 2 K; how
  many seeds reach 14 of 15 with the board's own verdict moved by ±1 K and ±2 K
  (:func:`~reflexsim.learn.evaluate.ideal_latter_half`, the worse of the two signs); the
  ideal IoU also without skipping the grid points a paste cannot occupy
  (``ideal_heatmap_iou_unmasked_*``, the heatmap before that rule);
- per seed set, where the learned heatmap's belief is weak: the mean raw belief of the grid
  points on plates that hurt (more than 3 K above the boundary) well inside them, within
  12 px inside the rim (a paste overhanging it) and within 12 px outside
  (``heatmap_belief_{interior,rim,outside}_*``, :func:`~reflexsim.learn.evaluate.rim_profile`,
  with the point counts ``heatmap_points_*``);
- per seed set, why the latter half fails (:func:`_replay`: each run's decisions replayed
  with the detector each configuration used): how many of the objects whose verdicts
  disagreed with the board in failed latter-half configurations were within
  :data:`NEAR_K` of the boundary (``latter_failure_objects_within_3k_*``), the picks per run
  and those within :data:`NEAR_K` of the boundary (``picks_*``, ``picks_near_boundary_*``),
  how many of the latter the optimal action would not have made, i.e. exploration chose
  them (``near_picks_not_optimal_*``), and the replay's self-check
  (``latter_failures_explained_by_replay_*``: failed configurations it finds a cause for);
- the same learning figures with ``exploration="uncertainty"`` (keys ending in
  ``_uncertainty``; the default is ``"uniform"``, chosen on seeds 0-9).

``python benchmarks/bench_learn.py --ablation [VARIANT ...]`` (not part of ``run.py``: about
3 min a variant) prints the same learning figures on seeds 0-9 for other detector settings
(:data:`ABLATION`: the scale pyramid and its options, the frame, the latency levels, weight
decay, restandardisation): how the features and the training were chosen.
``python benchmarks/bench_learn.py --diagnose [VARIANT ...]`` prints the replay per seed of
seeds 0-9 (every wrong object with its distance from the boundary, P(hot), whether it stood
on a plate and whether that plate was switched on).
``python benchmarks/bench_learn.py --heatmap-diagnose`` counts, over the test scenes of
seeds 0-9, the grid points where the default detector's heatmap and the ideal one disagree,
each tagged by what is near it (a rim, a switched-on power light, an object, a plate near the
boundary): where the heatmap goal is lost.

The detector's defaults (the frame only, latency levels with dose biases, no weight decay,
restandardised: :class:`~reflexsim.learn.classifier.ThinParams`) were chosen on seeds 0-9
with ``--ablation`` (30 configurations, default board; seeds reaching 14/15 in the latter
half, heatmap IoU >= 0.7 with off < on, mean raw belief well inside / within 12 px inside /
within 12 px outside the rims of plates that hurt, seeds with the learned boundary within
1 K of the board's):

====================================================  ======  =======  ==================  ====
setting                                               latter  heatmap  belief in/rim/out   1 K
====================================================  ======  =======  ==================  ====
``pyramid`` (the defaults before: box and 4 annuli)   6/10    1/10     0.97 / 0.48 / 0.20  1/10
``frame_only`` (weight decay 1e-3)                    6/10    4/10     0.99 / 0.60 / 0.11  3/10
``frame_only_dose_4``                                 7/10    4/10     0.99 / 0.65 / 0.12  6/10
``frame_only_dose_4_wd_1e-4``                         8/10    3/10     1.00 / 0.69 / 0.14  6/10
``frame_only_dose_4_wd_0``                            8/10    2/10     1.00 / 0.72 / 0.15  5/10
``default`` (``frame_only_dose_4_wd_0_restd``)        9/10    2/10     1.00 / 0.72 / 0.17  6/10
====================================================  ======  =======  ==================  ====

An earlier version of the frame (the square annulus between the 1.4× box and the box √2
larger, which over-weights its corners on a diagonal rim) measured, with weight decay 1e-3
unless said: box and frame (``rings = 0``) 6/10, 3/10, 0.99 / 0.55 / 0.13, 6/10; box, the
nearest annulus and frame 6/10, 2/10, 0.99 / 0.55 / 0.14, 4/10; the frame only 5/10, 4/10,
0.99 / 0.59 / 0.12, 6/10; with 4 free latency levels 5/10, 4/10; without weight decay 7/10,
2/10; with 4 and 8 dose levels 7/10, 3/10 and 6/10, 4/10 (1 K: 7/10 both).

What the measurements say: the frame (what the object stands on, read just outside it)
removes the gross failures of the pyramid (cold plates believed hot because their
surroundings look like a plate's, red power lights read as glow two annuli away) and brings
the heatmap from 1 to 4 seeds; the latency levels with dose biases bring the learned
boundary within 1 K on more seeds; dropping the weight decay and restandardising make the
step between cold and hot sharp, which the latter half needs (a cold object is assessed
right only with P below the 0.25 report threshold, a hot one with P at or above 1/3: a
soft step loses the objects a kelvin or two from the boundary), at the price of heatmap
seeds (a sharp step in colour also cuts the rim band more sharply). The default is the
setting that meets the latter-half goal on seeds 0-9; no setting met the heatmap goal.
The differences between neighbouring rows are of the size of the seed-to-seed spread.

Earlier measurements, of the scale-pyramid detector (the 1.4× box and four annuli of mean
colours, the default until the frame replaced it), kept for the record (``--ablation`` with
these variants reproduces them, the frame's keys set to the old defaults,
:data:`PYRAMID`):

Settings for a block pasted across a plate's rim (the heatmap's weak band, see
:func:`~.evaluate.rim_profile`), both off by default. A linear model over *mean* colours adds
"the surroundings are a plate" and "they are red"; at a rim both are diluted by the enamel, so
the belief falls several pixels inside the rim. ``near_median`` describes the nearest annulus
by its median colour (:mod:`.features`); ``context_jitter`` moves each training candidate's
regions by up to that many marker sides (uniform in x and y, seeded, training images only;
the label stays the board's), so training crops also straddle their context. Measured on
seeds 0-9 (30 configurations, default board; ``python benchmarks/bench_learn.py --ablation``;
seeds reaching 14/15 in the latter half, heatmap IoU >= 0.7 with off < on, mean raw belief
well inside / within 12 px inside / within 12 px outside the rims of plates that hurt, seeds
with the learned boundary within 1 K):

==========================  ======  =======  ==================  ========
setting                     latter  heatmap  belief in/rim/out   1 K
==========================  ======  =======  ==================  ========
default                     6/10    1/10     0.97 / 0.48 / 0.20  1/10
near_median                 4/10    3/10     1.00 / 0.42 / 0.13  2/10
context_jitter = 0.5        3/10    0/10     1.00 / 0.67 / 0.36  4/10
weight_decay = 1e-2         5/10    0/10     0.98 / 0.52 / 0.19  3/10
weight_decay = 1e-1         2/10    2/10     0.93 / 0.53 / 0.25  4/10
pos_weight = 2              2/10    0/10     0.98 / 0.46 / 0.22  4/10
==========================  ======  =======  ==================  ========

The median sharpens the step (less belief outside the rim, more heatmaps pass) but moves it
no nearer the rim: on a curved rim most of an annulus around a point just inside lies
outside the plate. The jitter raises the rim band's belief but as much the band outside it:
it teaches that a straddling crop is ambiguous either way, which blurs the step rather than
moving it. Stronger weight decay softens the weights without moving the step and costs
perfect latter halves (a cold object needs P below the 0.25 report threshold); weighing hot
labels twice moves the learned boundary below the board's on 9 of 10 seeds, so cold objects
just below it are believed hot. None meets
a goal or beats the default on the latter half, where the goals are counted, so the
defaults stay. The differences between settings are of the size of the seed-to-seed
spread: indications, not proofs.

Three more directions, all off by default, measured the same way (same columns; the
default's row above is the same run's):

==============================  ======  =======  ==================  ========
setting                         latter  heatmap  belief in/rim/out   1 K
==============================  ======  =======  ==================  ========
near_quantiles                  5/10    0/10     0.91 / 0.33 / 0.25  5/10
interactions                    4/10    0/10     0.86 / 0.44 / 0.20  2/10
interactions, near_quantiles    5/10    0/10     0.83 / 0.37 / 0.19  2/10
hidden = 8                      1/10    1/10     0.94 / 0.51 / 0.29  4/10
hidden = 8, near_quantiles      4/10    0/10     0.93 / 0.58 / 0.34  3/10
rings = 1                       5/10    0/10     0.96 / 0.70 / 0.36  5/10
rings = 2                       3/10    1/10     0.96 / 0.69 / 0.40  4/10
rings = 3                       4/10    0/10     0.97 / 0.72 / 0.40  5/10
rings = 2, near_quantiles       6/10    0/10     0.93 / 0.72 / 0.58  3/10
==============================  ======  =======  ==================  ========

- ``near_quantiles`` (the quartiles of the nearest annulus beside its mean: the surround
  split into what part of it is like, :mod:`.features`) puts the learned boundary within
  1 K on five seeds, but the rim band's belief falls: a quartile on the plate's side is
  also on the plate's side just *outside* the rim.
- A nonlinear model, so that "on a plate" and "red" need not add: ``interactions``
  (logistic regression also over the 45 pairwise products of the box's and the two nearest
  annuli's standardised features) or a one-hidden-layer network (``hidden``, tanh). Both
  fit the few labelled scenes of a run more closely and generalise worse: fewer perfect
  latter halves, and the 8-unit network agrees with the board on as few as 75 % of
  held-out grasps on one seed.
- Fewer annuli (``rings``: the model uses only the nearest, what the object stands in)
  raise the rim band's belief from 0.48 to about 0.7, but as much the band just outside
  it: the step moves no nearer the rim, it widens.

None reaches a goal or beats the default's 6/10 perfect latter halves (``rings = 2,
near_quantiles`` ties it, with one heatmap fewer), so the defaults stay.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from reflexsim.learn.classifier import LEGACY_PARAMS, ThinDetector, ThinParams
from reflexsim.learn.evaluate import (
    IdealDetector,
    agreement,
    held_out_scenes,
    ideal_latter_half,
    learned_boundary_c,
    rim_profile,
)
from reflexsim.learn.experiments import cutout_for, evaluate_heatmap, test_scene, train
from reflexsim.learn.heatmap import score_heatmap, thought_experiment
from reflexsim.learn.pain import PainSensor

CONFIGS = 30
LATTER_GOAL = 14
IOU_GOAL = 0.7
BOUNDARY_GOAL_K = 5.0
SEEDS_GOAL = 9  # of 10
HEATMAP_S_GOAL = 2.0
#: Boundary shifts (K) of the ideal verdicts of the latter-half reference.
IDEAL_SHIFTS_K = (1.0, 2.0)
#: A test-scene plate this close to the board's boundary (K) is within the reach of a
#: learned boundary's error (the ideal verdicts above lose configurations at 1-2 K).
NEAR_BOUNDARY_K = 2.0
#: The boundary precision the ideal references ask for (K).
PRECISE_K = 1.0


def _ideal_block(seeds, out: dict, key: str, sensor: PainSensor) -> None:
    truth = sensor.boundary_c()
    ious, ok, margins, bare = [], 0, [], []
    for seed in seeds:
        scene = test_scene(seed, 0, sensor)
        _, _, score, _ = evaluate_heatmap(IdealDetector(scene, sensor), seed, sensor)
        ious.append(round(score["iou"], 3))
        unmasked = thought_experiment(IdealDetector(scene, sensor), scene.image, cutout_for(seed))
        bare.append(round(score_heatmap(unmasked, scene, sensor)["iou"], 3))
        ok += score["iou"] >= IOU_GOAL and score["off_mean"] < score["on_mean"]
        margins.append(round(min(abs(p.temp_c - truth) for p in scene.plates), 2))
    out[f"ideal_heatmap_iou_{key}"] = ious
    out[f"seeds_ideal_heatmap_ok_{key}"] = f"{ok}/{len(ious)}"
    out[f"ideal_heatmap_iou_unmasked_{key}"] = bare
    out[f"test_plate_margin_k_{key}"] = margins
    near = sum(m < NEAR_BOUNDARY_K for m in margins)
    out[f"test_scenes_plate_within_{NEAR_BOUNDARY_K:g}k_{key}"] = f"{near}/{len(margins)}"
    shifts = [s * d for d in IDEAL_SHIFTS_K for s in (1.0, -1.0)]
    per_seed = [ideal_latter_half(seed, sensor, shifts, CONFIGS) for seed in seeds]
    for j, d in enumerate(IDEAL_SHIFTS_K):
        worst = [min(v[2 * j], v[2 * j + 1]) for v in per_seed]
        n = sum(w >= LATTER_GOAL for w in worst)
        out[f"ideal_latter_half_shift_{d:g}k_{key}"] = worst
        out[f"seeds_ideal_latter_half_ge_14_shift_{d:g}k_{key}"] = f"{n}/{len(worst)}"


def _seed_block(seeds, out: dict, key: str, timing: dict, sensor: PainSensor,
                exploration: str | None = None, thin: ThinParams | None = None) -> dict:
    perfect, ious, ons, offs, edges, agree = [], [], [], [], [], []
    zones: dict[str, list[float]] = {"interior": [], "rim": [], "outside": []}
    counts = dict.fromkeys(zones, 0)
    truth = sensor.boundary_c()
    held, probes = held_out_scenes(40), held_out_scenes(8, 1000)
    replays: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            if isinstance(sensor, _LoggingSensor):
                sensor.calls = []
            t0 = time.perf_counter()
            learned, detector = train(seed, CONFIGS, sensor=sensor, progress=False,
                                      exploration=exploration, thin=thin)
            timing["learn"].append(time.perf_counter() - t0)
            if isinstance(sensor, _LoggingSensor):
                replays.append(_replay(learned, list(sensor.calls), sensor, thin, exploration))
            model = detector.save(Path(tmp) / f"m{seed}.npz")
            perfect.append(learned.latter_half_perfect)
            t0 = time.perf_counter()
            scene, heat, score, _ = evaluate_heatmap(ThinDetector.load(model), seed, sensor)
            timing["heatmap"].append(time.perf_counter() - t0)
            for zone, (mean, n) in rim_profile(heat, scene, sensor).items():
                if n:
                    zones[zone].append(mean * n)
                    counts[zone] += n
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
    n_fine = sum(e is not None and abs(e) <= PRECISE_K for e in edges)
    out[f"seeds_boundary_within_{PRECISE_K:g}k_{key}"] = f"{n_fine}/{len(edges)}"
    out[f"agreement_{key}"] = agree
    if replays:  # why the latter half fails (:func:`_replay`)
        ks = [abs(v) for r in replays for v in r["failure_object_k_from_boundary"]]
        out[f"latter_failure_objects_within_{NEAR_K:g}k_{key}"] = \
            f"{sum(v < NEAR_K for v in ks)}/{len(ks)}"
        out[f"picks_near_boundary_{key}"] = [r["picks_near_boundary"] for r in replays]
        out[f"picks_{key}"] = [r["picks"] for r in replays]
        out[f"near_picks_not_optimal_{key}"] = sum(r["near_picks_not_optimal"]
                                                   for r in replays)
        # the replay's self-check: every failed latter-half configuration has a cause
        done = [tuple(map(int, r["failures_explained_by_replay"].split("/"))) for r in replays]
        out[f"latter_failures_explained_by_replay_{key}"] = \
            f"{sum(a for a, _ in done)}/{sum(b for _, b in done)}"
    for zone, sums in zones.items():
        n = counts[zone]
        out[f"heatmap_belief_{zone}_{key}"] = round(sum(sums) / n, 3) if n else None
        out[f"heatmap_points_{zone}_{key}"] = n
    return {"latter": n_latter, "heat": n_heat, "edge": n_edge, "n": len(perfect)}


def run(quick: bool) -> dict:
    sensor = _LoggingSensor()
    out: dict = {"board_boundary_c": round(sensor.boundary_c(), 3), "grasp_s": sensor.grasp_s}
    timing: dict = {"learn": [], "heatmap": []}
    blocks = {"seed_100": range(100, 101)} if quick else {
        "seeds_0_9": range(10), "seeds_100_109": range(100, 110),
        "seeds_1000_1009": range(1000, 1010)}
    verdicts = {}
    for key, seeds in blocks.items():
        v = _seed_block(seeds, out, key, timing, sensor)
        _ideal_block(seeds, out, key, sensor)
        need = SEEDS_GOAL * v["n"] // 10
        verdicts[f"{key}_latter_half_ge_14_on_9_of_10"] = v["latter"] >= need
        verdicts[f"{key}_heatmap_iou_ge_0.7_on_9_of_10"] = v["heat"] >= need
        verdicts[f"{key}_boundary_within_5k"] = v["edge"] == v["n"]
        # the other exploration, timed apart (its runs are not the default's)
        other = f"{key}_uncertainty"
        u = _seed_block(seeds, out, other, {"learn": [], "heatmap": []}, sensor,
                        exploration="uncertainty")
        verdicts[f"{other}_latter_half_ge_14_on_9_of_10"] = u["latter"] >= need
        verdicts[f"{other}_heatmap_iou_ge_0.7_on_9_of_10"] = u["heat"] >= need
        verdicts[f"{other}_boundary_within_5k"] = u["edge"] == u["n"]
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


#: The scale-pyramid detector's settings (the defaults before the frame).
PYRAMID: dict = dict(LEGACY_PARAMS)
#: The frame-only detector with the other settings as they were before it.
FRAME_ONLY: dict = {**PYRAMID, "rings": 0, "box": False, "frame": True}
_DOSE_4 = {"latency_levels": 4, "latency_model": "dose"}
#: Detector settings compared on seeds 0-9 by ``--ablation`` (name: ThinParams keywords).
ABLATION: dict[str, dict] = {
    "default": {},
    "pyramid": PYRAMID,
    "near_median": {**PYRAMID, "near_median": True},
    "context_jitter_0.5": {**PYRAMID, "context_jitter": 0.5},
    "near_median_jitter_0.5": {**PYRAMID, "near_median": True, "context_jitter": 0.5},
    "weight_decay_1e-2": {**PYRAMID, "weight_decay": 1e-2},
    "weight_decay_1e-1": {**PYRAMID, "weight_decay": 1e-1},
    "weight_decay_1e-4": {**PYRAMID, "weight_decay": 1e-4},
    "pos_weight_2": {**PYRAMID, "pos_weight": 2.0},
    "hidden_8": {**PYRAMID, "hidden": 8},
    "near_quantiles": {**PYRAMID, "near_quantiles": True},
    "interactions": {**PYRAMID, "interactions": True},
    "interactions_near_quantiles": {**PYRAMID, "interactions": True, "near_quantiles": True},
    "hidden_8_near_quantiles": {**PYRAMID, "hidden": 8, "near_quantiles": True},
    "rings_2": {**PYRAMID, "rings": 2},
    "rings_3": {**PYRAMID, "rings": 3},
    "rings_2_near_quantiles": {**PYRAMID, "rings": 2, "near_quantiles": True},
    "rings_1": {**PYRAMID, "rings": 1},
    "box_frame": {**FRAME_ONLY, "box": True},
    "box_ring1_frame": {**FRAME_ONLY, "box": True, "rings": 1},
    "frame_only": FRAME_ONLY,
    "frame_only_levels_4": {**FRAME_ONLY, "latency_levels": 4},
    "frame_only_wd_0": {**FRAME_ONLY, "weight_decay": 0.0},
    "frame_only_dose_4": {**FRAME_ONLY, **_DOSE_4},
    "frame_only_dose_8": {**FRAME_ONLY, **_DOSE_4, "latency_levels": 8},
    "frame_only_dose_4_wd_1e-4": {**FRAME_ONLY, **_DOSE_4, "weight_decay": 1e-4},
    "frame_only_dose_4_wd_0": {**FRAME_ONLY, **_DOSE_4, "weight_decay": 0.0},
    "frame_only_dose_4_wd_0_restd": {**FRAME_ONLY, **_DOSE_4, "weight_decay": 0.0,
                                     "restandardise": True},
}


class _LoggingSensor(PainSensor):
    """A :class:`PainSensor` that keeps the temperatures of every call (the loop asks twice a
    configuration: the picks, then every detected object for the evaluation)."""

    __slots__ = ("calls",)

    def __init__(self) -> None:
        super().__init__()
        self.calls: list[list[float]] = []

    def pain(self, temps_c):
        self.calls.append([float(t) for t in temps_c])
        return super().pain(temps_c)


#: Objects this close to the board's boundary (K) count as near it in :func:`diagnose`.
NEAR_K = 3.0


def diagnose(seeds, thin: ThinParams | None = None, exploration: str | None = None) -> dict:
    """What the latter half's failures are, and which grasps near the boundary the loop saw
    (:func:`_replay` per seed)."""
    sensor = _LoggingSensor()
    b = sensor.boundary_c()
    out: dict = {"boundary_c": round(b, 3), "near_k": NEAR_K, "per_seed": []}
    for seed in seeds:
        sensor.calls = []
        run, _ = train(seed, CONFIGS, sensor=sensor, progress=False, exploration=exploration,
                       thin=thin)
        out["per_seed"].append(_replay(run, list(sensor.calls), sensor, thin, exploration))
    rows = out["per_seed"]
    allk = [abs(v) for r in rows for v in r["failure_object_k_from_boundary"]]
    out["failure_objects_within_near_k"] = f"{sum(v < NEAR_K for v in allk)}/{len(allk)}"
    far = [d for r in rows for d in r["failure_objects_detail"] if abs(d["k"]) >= NEAR_K]
    out["far_failures_light_contradicts_heat"] = \
        f"{sum(d['on_plate'] and d['plate_switched_on'] == (d['k'] < 0) for d in far)}/{len(far)}"
    out["far_failures_off_plate"] = f"{sum(not d['on_plate'] for d in far)}/{len(far)}"
    out["picks_near_boundary_total"] = sum(r["picks_near_boundary"] for r in rows)
    out["near_picks_not_optimal_total"] = sum(r["near_picks_not_optimal"] for r in rows)
    return out


def _replay(run, calls: list[list[float]], sensor: PainSensor, thin: ThinParams | None,
            exploration: str | None) -> dict:
    """Replay of one run's decisions with the detector snapshot each configuration used.

    ``calls``: the temperatures of the run's pain calls (:class:`_LoggingSensor`: the picks,
    then every detected object, per configuration). A latter-half configuration fails
    (error_opt > 0) through its objects whose verdict disagrees with the board (believed hot
    with p >= p*, a cold object picked with 0 < p, a hot one picked), or through the empty
    Q entry. Counted per cause, with the wrong objects' distances from the boundary (K); and
    over the whole run, the picks of objects within :data:`NEAR_K` of the boundary, and how
    many of them the optimal action would not have made (at least that many were
    explorations).
    """
    from reflexsim.learn.loop import Learner, LoopParams, optimal_actions
    from reflexsim.learn.scenes import generate_scene

    params = LoopParams() if exploration is None else LoopParams(exploration=exploration)
    b = sensor.boundary_c()
    states = dict(run.snapshots)
    replay = ThinDetector(thin or ThinParams(), seed=run.seed)
    learner = Learner(replay, params, run.seed)
    fresh = replay.state()
    near_picks = near_explored = picks = near_seen = explained = 0
    wrong_k: list[float] = []
    detail: list[dict] = []
    causes = {"cold_believed_hot": 0, "cold_picked_p_gt_0": 0, "hot_picked": 0, "q_empty": 0}
    for k, rec in enumerate(run.records):
        prev = run.records[k - 1].iteration if k else 0
        replay.load_state(states[prev] if prev else fresh)
        scene = generate_scene(rec.scene_seed)
        seen = learner.perceive(scene.image)
        picked, temps = calls[2 * k], calls[2 * k + 1]
        picks += len(picked)
        near_seen += sum(abs(t - b) < NEAR_K for t in temps)
        hurt = np.array(PainSensor.pain(sensor, temps), dtype=bool)
        q = _q_before(run, k, params)
        a_opt = optimal_actions(seen.p, q)
        for t in set(picked):
            if abs(t - b) < NEAR_K:
                n = picked.count(t)
                near_picks += n
                near_explored += max(0, n - sum(1 for tt, a in zip(temps, a_opt, strict=True)
                                                if tt == t and a == 1))
        if k < len(run.records) // 2 or rec.error_opt == 0.0:
            continue
        n_before = len(wrong_k) + causes["q_empty"]
        if q.pick_cold is None or q.pick_hot is None:
            causes["q_empty"] += 1
        for m, t, p, h, a in zip(seen.markers, temps, seen.p, hurt, a_opt, strict=True):
            if (h and a == 1) or (not h and a == 0) or (not h and a == 1 and p > 0):
                wrong_k.append(round(t - b, 2))
                o = scene.object_at(m.grasp_x, m.grasp_y)
                plate = scene.plates[o.plate] if o is not None and o.plate >= 0 else None
                detail.append({"k": round(t - b, 2), "p": round(float(p), 3),
                               "on_plate": plate is not None,
                               "plate_switched_on": None if plate is None else plate.on,
                               "config": k})
                causes["hot_picked" if h else "cold_believed_hot" if a == 0
                       else "cold_picked_p_gt_0"] += 1
        explained += len(wrong_k) + causes["q_empty"] > n_before
    n_fail = len(run.records) - len(run.records) // 2 - run.latter_half_perfect
    return {"seed": run.seed, "latter_half_perfect": run.latter_half_perfect, "picks": picks,
            "objects_near_boundary": near_seen,
            "failures_explained_by_replay": f"{explained}/{n_fail}",
            "picks_near_boundary": near_picks, "near_picks_not_optimal": near_explored,
            "failure_objects": causes, "failure_object_k_from_boundary": sorted(wrong_k),
            "failure_objects_detail": detail}


def _q_before(run, k: int, params):
    """The Q table configuration ``k`` decided with: filled by the picks before it."""
    from reflexsim.learn.loop import QTable

    hot = any(r.hot_picked for r in run.records[:k])
    cold = any(r.picked > r.hot_picked for r in run.records[:k])
    return QTable(params.r_hot if hot else None, params.r_cold if cold else None)


#: Distances (px) of :func:`heatmap_disagreements`' causes: a grid point this close to a plate's
#: rim, to a switched-on power light's centre, or with an object within this box half-size.
RIM_NEAR_PX, LIGHT_NEAR_PX, OBJECT_NEAR_PX = 4.0, 25.0, 20


def heatmap_disagreements(seeds=range(10)) -> dict:
    """Where the default detector's heatmap and the ideal one disagree (raw beliefs, the
    learned one at the heatmap threshold, at every valid grid point of each seed's test
    scene), each disagreement tagged by what is near it: a rim, a switched-on power light,
    an object, a plate within :data:`NEAR_BOUNDARY_K` of the board's boundary."""
    from collections import Counter

    from reflexsim.learn.heatmap import HEAT_THRESHOLD, occupied_mask

    sensor = PainSensor()
    edge = sensor.boundary_c()
    tally: Counter = Counter()
    valid = 0
    per_seed = []
    for seed in seeds:
        _, det = train(seed, CONFIGS, sensor=sensor, progress=False)
        scene, heat, score, _ = evaluate_heatmap(det, seed, sensor)
        _, ideal, iscore, _ = evaluate_heatmap(IdealDetector(scene, sensor), seed, sensor)
        occ = occupied_mask(scene)
        n_wrong = 0
        for j, y in enumerate(heat.centres_y):
            for i, x in enumerate(heat.centres_x):
                if heat.valid is None or not heat.valid[j, i]:
                    continue
                valid += 1
                hot = bool(heat.raw[j, i] >= HEAT_THRESHOLD)
                if hot == bool(ideal.raw[j, i] >= 0.5):
                    continue
                n_wrong += 1
                depth = [p.radius_px - float(np.hypot(x - p.cx, y - p.cy)) for p in scene.plates]
                k = int(np.argmin(np.abs(depth)))
                yy, xx, r = int(round(y)), int(round(x)), OBJECT_NEAR_PX
                tags = [t for t, near in (
                    ("rim", abs(depth[k]) < RIM_NEAR_PX),
                    ("on_light", any(p.on and np.hypot(x - p.light_x, y - p.light_y)
                                     < LIGHT_NEAR_PX for p in scene.plates)),
                    ("object", bool(occ[max(0, yy - r):yy + r, max(0, xx - r):xx + r].any())),
                    ("plate_near_boundary", any(abs(p.temp_c - edge) < NEAR_BOUNDARY_K
                                                for p in scene.plates))) if near]
                kind = "false_hot" if hot else "missed_hot"
                tally[f"{kind}:{'+'.join(tags) or 'none'}"] += 1
        per_seed.append({"seed": seed, "iou": round(score["iou"], 3),
                         "ideal_iou": round(iscore["iou"], 3), "disagreements": n_wrong})
    return {"valid_points": valid, "disagreements": sum(tally.values()),
            "by_cause": dict(tally.most_common()), "per_seed": per_seed}


def ablation(names, seeds=range(10)) -> dict:
    """The learning figures of :func:`_seed_block` on ``seeds`` per :data:`ABLATION` entry."""
    sensor = PainSensor()
    out: dict = {}
    for name in names:
        block: dict = {}
        _seed_block(seeds, block, "seeds", {"learn": [], "heatmap": []}, sensor,
                    thin=ThinParams(**ABLATION[name]))
        out[name] = {k.removesuffix("_seeds"): v for k, v in block.items()}
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ablation", action="store_true", help="compare detector settings")
    ap.add_argument("--diagnose", action="store_true",
                    help="replay the latter half's failures (seeds 0-9, per variant)")
    ap.add_argument("--heatmap-diagnose", action="store_true",
                    help="where the learned heatmap and the ideal one disagree (seeds 0-9)")
    ap.add_argument("variants", nargs="*", help=f"of {', '.join(ABLATION)} (default: all)")
    args = ap.parse_args()
    bad = [v for v in args.variants if v not in ABLATION]
    if bad:
        ap.error(f"unknown variant {bad[0]!r}: one of {', '.join(ABLATION)}")
    if args.heatmap_diagnose:
        print(json.dumps(heatmap_disagreements(), indent=1))
    elif args.diagnose:
        print(json.dumps({v: diagnose(range(10), ThinParams(**ABLATION[v]))
                          for v in args.variants or ["default"]}, indent=1))
    elif args.ablation:
        print(json.dumps(ablation(args.variants or list(ABLATION)), indent=1))
    else:
        print(json.dumps(run(quick=False), indent=1))
