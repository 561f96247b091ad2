"""``reflexsim learn`` and ``reflexsim heatmap``: Algorithm 1 and the thought experiment."""

from __future__ import annotations

import argparse
import json
import sys

from tqdm import tqdm

from ..cli_checks import SEED_MAX, check_work, check_writable, number
from ..validation import ParameterError
from .classifier import ThinDetector
from .heatmap import first_cutout, score_heatmap, thought_experiment
from .loop import LearningRun, LoopParams, run_learning, scene_seed
from .scenes import SceneSpec, generate_scene

__all__ = ["register", "train", "evaluate_heatmap", "test_scene", "UNSEEN_SPEC"]

#: Scenes of the generalisation test (Fig. 9b): unseen objects, a few blocks, some clutter.
UNSEEN_SPEC = SceneSpec(unseen=3, blocks_min=1, blocks_max=2, distractors_max=2)


#: Seeds: any non-negative integer numpy accepts (printable in JSON).
_SEED = number("", 0, SEED_MAX, integer=True)


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def train(seed: int, configs: int, *, progress: bool = True) -> tuple[LearningRun, ThinDetector]:
    """Run Algorithm 1 with a progress bar on stderr; returns the run and the trained detector."""
    try:
        params = LoopParams(configs=configs)
    except ParameterError as exc:
        raise exc.with_prefix("--configs") from None
    detector = ThinDetector(seed=seed)
    with tqdm(total=configs, desc="stove configurations", unit="cfg", file=sys.stderr,
              disable=not progress, leave=False) as bar:
        def tick(rec):
            bar.set_postfix(n=rec.iteration, eps=f"{rec.epsilon:.2f}")
            bar.update(1)

        run = run_learning(seed, params, detector=detector, on_config=tick)
    return run, detector


def test_scene(seed: int, k: int = 0):
    """Scene ``k`` of the generalisation test belonging to a run with ``seed``."""
    return generate_scene(scene_seed(seed, 100_000 + k), UNSEEN_SPEC)


def evaluate_heatmap(run: LearningRun, detector: ThinDetector, seed: int, k: int = 0):
    """Heatmap and scores of the trained detector on test scene ``k`` (cutout from config 1)."""
    cutout = first_cutout(generate_scene(run.records[0].scene_seed).image)
    scene = test_scene(seed, k)
    heat = thought_experiment(detector, scene.image, cutout)
    return scene, heat, score_heatmap(heat, scene), cutout


#: Runs from this many configurations on are timed first (a pilot of LEARN_PILOT).
LEARN_ESTIMATE_FROM = 300
LEARN_PILOT = 3
#: Longest learning run started without confirmation (s).
LEARN_MAX_SECONDS = 3600.0


def _check_size(args: argparse.Namespace) -> None:
    """Estimate a long run from a short pilot (per-configuration cost grows with the training
    set, so the estimate is a lower bound) and refuse it beyond an hour unless confirmed."""
    try:
        LoopParams(configs=args.configs)  # its range first, before any pilot
    except ParameterError as exc:
        from ..cli import UserError

        raise UserError(f"--configs: {exc.message}") from None
    if args.configs < LEARN_ESTIMATE_FROM:
        return
    import time

    t0 = time.perf_counter()
    train(args.seed, LEARN_PILOT, progress=False)
    secs = (time.perf_counter() - t0) * args.configs / LEARN_PILOT
    what = f"{args.command} --configs {args.configs}"
    check_work(what, secs, 0.0, max_seconds=LEARN_MAX_SECONDS, max_bytes=float("inf"))
    print(f"reflexsim: {what}: estimated at least {secs:.3g} s", file=sys.stderr)


def _png(path):
    """``path`` with ``.png`` added when it has no suffix (what matplotlib writes)."""
    from pathlib import Path

    p = Path(path)
    return p if p.suffix else p.with_suffix(".png")


def _cmd_learn(args: argparse.Namespace) -> int:
    if args.plot:
        check_writable(_png(args.plot), "--plot")
    _check_size(args)
    run, _ = train(args.seed, args.configs, progress=not args.no_progress)
    if args.plot:
        from .plots import plot_learning

        print(f"wrote {_png(plot_learning(run, _png(args.plot)))}", file=sys.stderr)
    if args.json:
        print(json.dumps(run.to_json(), indent=1))
    else:
        print(f"seed {run.seed}: {len(run.records)} configurations, "
              f"{sum(r.trained for r in run.records)} trainings, "
              f"latter half perfect {run.latter_half_perfect}/"
              f"{len(run.records) - len(run.records) // 2}, "
              f"hot picks {run.hot_picks_total}")
    return 0


def _cmd_heatmap(args: argparse.Namespace) -> int:
    if args.out:
        check_writable(_png(args.out), "--out")
    _check_size(args)
    run, detector = train(args.seed, args.configs, progress=not args.no_progress)
    picks = sorted({run.snapshots[0][0], run.snapshots[len(run.snapshots) // 2][0]}) \
        if run.snapshots else []
    n_maps = 1 + (len(picks) + 2 if args.out else 0)  # thought experiments, ~2 s each
    bar = tqdm(total=n_maps, desc="heatmaps", unit="map", file=sys.stderr,
               disable=args.no_progress, leave=False)
    scene, heat, score, cutout = evaluate_heatmap(run, detector, args.seed)
    bar.update(1)
    if args.out:
        from .plots import plot_heatmaps

        items = []
        final_state = detector.state()
        states = dict(run.snapshots)
        for n in picks:  # Fig. 9a: the same scene through earlier networks
            detector.load_state(states[n])
            h = thought_experiment(detector, scene.image, cutout)
            items.append((scene, h, f"after training {n}"))
            bar.update(1)
        detector.load_state(final_state)
        items.append((scene, heat, f"final (IoU {score['iou']:.2f})"))
        for k in (1, 2):  # Fig. 9b: more scenes with unseen objects
            s2, h2, sc2, _ = evaluate_heatmap(run, detector, args.seed, k)
            items.append((s2, h2, f"unseen scene {k + 1} (IoU {sc2['iou']:.2f})"))
            bar.update(1)
        print(f"wrote {plot_heatmaps(items, _png(args.out))}", file=sys.stderr)
    bar.close()
    doc = {"grid": [[round(float(v), 6) for v in row] for row in heat.grid], **score}
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"seed {args.seed}: IoU {score['iou']:.3f}, on-plate mean {score['on_mean']:.3f}, "
              f"off-plate mean {score['off_mean']:.3f}")
    return 0


def register(subparsers) -> None:
    """Add ``learn`` and ``heatmap`` to the ``reflexsim`` command line."""
    p = subparsers.add_parser(
        "learn", help="learn hot objects from pain (the paper's Algorithm 1, Figs. 7-8)",
        description="Run the epsilon-greedy iterative learning process over random stove "
                    "configurations; pain labels come from the reflex board simulation.")
    p.add_argument("--configs", type=_positive, default=30, help="stove configurations (30)")
    p.add_argument("--seed", type=_SEED, default=0, help="seed of everything random (0)")
    p.add_argument("--json", action="store_true", help="print the run as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="write Figs. 7 and 8 to FILE.png")
    p.add_argument("--no-progress", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_cmd_learn)

    h = subparsers.add_parser(
        "heatmap", help="thought-experiment heatmap of the learned belief (Fig. 9)",
        description="Train as `reflexsim learn` does, then paste a block cutout over a 15x15 "
                    "grid of a scene with unseen objects and map the detector's belief.")
    h.add_argument("--seed", type=_SEED, default=0, help="seed of the run and the scene (0)")
    h.add_argument("--out", metavar="FILE.png", help="write the heatmap overlays (Fig. 9)")
    h.add_argument("--json", action="store_true", help="print grid, iou, on_mean, off_mean")
    h.add_argument("--configs", type=_positive, default=30,
                   help="stove configurations to train on first (30)")
    h.add_argument("--no-progress", "--quiet", action="store_true", help="no progress bar")
    h.set_defaults(handler=_cmd_heatmap)
