"""``reflexsim learn`` and ``reflexsim heatmap``: Algorithm 1 and the thought experiment.

Both take the board as every command does (``--params FILE.toml``, ``--set
SECTION.FIELD=VALUE``) and the grasp duration (``--grasp S``): pain is the reflex of that
board on a grasp of that length. ``learn --save model.npz`` keeps the trained detector;
``heatmap --model model.npz`` maps its belief without retraining.
"""

from __future__ import annotations

import argparse
import json
import sys

from tqdm import tqdm

from ..cli_checks import SEED_MAX, check_work, check_writable, number
from ..params import SET_HELP, BoardParams, apply_sets, load_toml
from ..validation import ParameterError
from .classifier import ThinDetector
from .heatmap import first_cutout, score_heatmap, thought_experiment
from .loop import LearningRun, LoopParams, run_learning, scene_seed
from .pain import GRASP_S, PainSensor
from .scenes import SceneSpec, generate_scene

__all__ = ["register", "train", "evaluate_heatmap", "test_scene", "UNSEEN_SPEC", "board_from",
           "cutout_for"]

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


def board_from(params: str | None, sets: list[str] | None) -> BoardParams:
    """The board of ``--params FILE`` (defaults without) with every ``--set KEY=VALUE`` applied
    (:func:`reflexsim.params.apply_sets`: engineering notation, validated together).

    Raises
    ------
    ParameterError
        A bad file, key or value (the message names the field, its unit and range).
    """
    return apply_sets(load_toml(params) if params else BoardParams(), sets or [])


def _sensor(args: argparse.Namespace) -> PainSensor:
    return PainSensor(board_from(args.params, args.set), args.grasp)


def train(seed: int, configs: int, *, sensor: PainSensor | None = None,
          progress: bool = True) -> tuple[LearningRun, ThinDetector]:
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

        run = run_learning(seed, params, detector=detector, pain=sensor or PainSensor(),
                           on_config=tick)
    return run, detector


def test_scene(seed: int, k: int = 0, sensor: PainSensor | None = None):
    """Scene ``k`` of the generalisation test belonging to a run with ``seed``.

    With a ``sensor``, the first candidate scene in which some plates hurt on its board and
    some do not (otherwise IoU and the hot/other means say nothing).
    """
    for j in range(TEST_SCENE_TRIES):
        scene = generate_scene(scene_seed(seed, 100_000 + 1000 * k + j), UNSEEN_SPEC)
        if sensor is None:
            return scene
        hurts = sensor.pain([p.temp_c for p in scene.plates])
        if any(hurts) and not all(hurts):
            return scene
    raise ParameterError("seed", seed, f"no test scene with both kinds of plates in "
                         f"{TEST_SCENE_TRIES} tries on this board")


#: Candidate scenes tried by :func:`test_scene`.
TEST_SCENE_TRIES = 200


def cutout_for(seed: int):
    """The block cutout of the heatmaps of ``seed``: from the run's first configuration."""
    return first_cutout(generate_scene(scene_seed(seed, 0)).image)


def evaluate_heatmap(detector: ThinDetector, seed: int, sensor: PainSensor, k: int = 0):
    """Heatmap and scores of ``detector`` on test scene ``k`` of ``seed`` against the board of
    ``sensor``; returns ``(scene, heat, score, cutout)``."""
    cutout = cutout_for(seed)
    scene = test_scene(seed, k, sensor)
    heat = thought_experiment(detector, scene.image, cutout)
    return scene, heat, score_heatmap(heat, scene, sensor), cutout


#: Runs from this many configurations on are timed first (a pilot of LEARN_PILOT).
LEARN_ESTIMATE_FROM = 300
LEARN_PILOT = 3
#: Longest learning run started without confirmation (s).
LEARN_MAX_SECONDS = 3600.0


def _check_size(args: argparse.Namespace, sensor: PainSensor | None = None) -> None:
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
    train(args.seed, LEARN_PILOT, sensor=sensor, progress=False)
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
    for opt in ("plot", "fig8"):
        if getattr(args, opt):
            check_writable(_png(getattr(args, opt)), f"--{opt}")
    if args.save:
        check_writable(args.save, "--save")
    if args.seeds is not None:
        return _cmd_learn_seeds(args)
    sensor = _sensor(args)
    _check_size(args, sensor)
    run, detector = train(args.seed, args.configs, sensor=sensor, progress=not args.no_progress)
    if args.save:
        detector.save(args.save)
        print(f"wrote {args.save}", file=sys.stderr)
    if args.plot:
        from .plots import plot_learning

        print(f"wrote {_png(plot_learning(run, _png(args.plot)))}", file=sys.stderr)
    if args.fig8:
        from .plots import plot_augmentations

        if run.example is None:
            print("reflexsim: warning: no training happened; no Fig. 8", file=sys.stderr)
        else:
            print(f"wrote {_png(plot_augmentations(run, _png(args.fig8)))}", file=sys.stderr)
    if args.json:
        print(json.dumps(run.to_json(), indent=1))
    else:
        print(f"seed {run.seed}: {len(run.records)} configurations, "
              f"{sum(r.trained for r in run.records)} trainings, "
              f"latter half perfect {run.latter_half_perfect}/"
              f"{len(run.records) - len(run.records) // 2}, "
              f"hot picks {run.hot_picks_total}")
    return 0


def _cmd_learn_seeds(args: argparse.Namespace) -> int:
    from .seeds import SeedTask, open_executor, parse_seed_range, run_seeds, summarise

    seeds = parse_seed_range(args.seeds)
    board = board_from(args.params, args.set)
    PainSensor(board, args.grasp)  # validates the grasp before any worker starts
    tasks = [SeedTask(s, args.configs, board, args.grasp) for s in seeds]
    with open_executor(args.executor, args.jobs) as ex:
        results = run_seeds(tasks, ex)
    summary = summarise(results)
    if args.plot:
        from .plots import plot_seeds

        print(f"wrote {_png(plot_seeds(summary, _png(args.plot)))}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"{summary['seeds']} seeds: perfect latter half on "
              f"{summary['perfect_latter_half']} ({summary['share_perfect_latter_half']:.1%}), "
              f"within one on {summary['latter_half_within_1']} "
              f"({summary['share_latter_half_within_1']:.1%})")
    return 0


def _cmd_heatmap(args: argparse.Namespace) -> int:
    if args.out:
        check_writable(_png(args.out), "--out")
    sensor = _sensor(args)
    run = None
    if args.model:
        detector = ThinDetector.load(args.model)
    else:
        _check_size(args, sensor)
        run, detector = train(args.seed, args.configs, sensor=sensor,
                              progress=not args.no_progress)
    scene, heat, score, cutout = evaluate_heatmap(detector, args.seed, sensor)
    if args.out:
        from .plots import plot_heatmaps

        items = []
        if run is not None and run.snapshots:  # Fig. 9a: the same scene through earlier nets
            final_state = detector.state()
            states = dict(run.snapshots)
            for n in sorted({run.snapshots[0][0], run.snapshots[len(run.snapshots) // 2][0]}):
                detector.load_state(states[n])
                items.append((scene, thought_experiment(detector, scene.image, cutout),
                              f"after training {n}"))
            detector.load_state(final_state)
        items.append((scene, heat, f"final (IoU {score['iou']:.2f})"))
        for k in (1, 2):  # Fig. 9b: more scenes with unseen objects
            s2, h2, sc2, _ = evaluate_heatmap(detector, args.seed, sensor, k)
            items.append((s2, h2, f"unseen scene {k + 1} (IoU {sc2['iou']:.2f})"))
        print(f"wrote {plot_heatmaps(items, _png(args.out), sensor)}", file=sys.stderr)
    doc = {"grid": [[round(float(v), 6) for v in row] for row in heat.grid], **score}
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"seed {args.seed}: IoU {score['iou']:.3f}, hot-plate mean {score['on_mean']:.3f}, "
              f"other-plate mean {score['off_mean']:.3f}")
    return 0


def _grasp(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not 0.0 < v <= 1e4:
        raise argparse.ArgumentTypeError(f"grasp duration must be in (0, 1e4] s, got {v:g}")
    return v


def _board_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    p.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    p.add_argument("--grasp", type=_grasp, default=GRASP_S, metavar="S",
                   help=f"duration of a grasp's contact, s ({GRASP_S:g})")


def register(subparsers) -> None:
    """Add ``learn`` and ``heatmap`` to the ``reflexsim`` command line."""
    from .seeds import EXECUTORS

    p = subparsers.add_parser(
        "learn", help="learn hot objects from pain (the paper's Algorithm 1, Figs. 7-8)",
        description="Run the epsilon-greedy iterative learning process over random stove "
                    "configurations; pain labels come from simulating each grasp on the board.")
    p.add_argument("--configs", type=_positive, default=30, help="stove configurations (30)")
    p.add_argument("--seed", type=_SEED, default=0, help="seed of everything random (0)")
    p.add_argument("--seeds", metavar="A:B",
                   help="run seeds A..B-1 and report the share with a perfect latter half")
    p.add_argument("--executor", choices=EXECUTORS, default="serial",
                   help="where --seeds runs (serial; thread, process: pools; dask: a "
                        "LocalCluster)")
    p.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="workers of the executor (0: one per core)")
    p.add_argument("--json", action="store_true", help="print the run (or the summary) as JSON")
    p.add_argument("--plot", metavar="FILE.png",
                   help="write Fig. 7 (or, with --seeds, the per-seed figure) to FILE.png")
    p.add_argument("--fig8", metavar="FILE.png",
                   help="write Fig. 8: the first training's augmented images and labels")
    p.add_argument("--save", metavar="MODEL.npz", help="save the trained detector")
    p.add_argument("--no-progress", "--quiet", action="store_true", help="no progress bar")
    _board_args(p)
    p.set_defaults(handler=_cmd_learn)

    h = subparsers.add_parser(
        "heatmap", help="thought-experiment heatmap of the learned belief (Fig. 9)",
        description="Paste a block cutout over a 15x15 grid of a scene with unseen objects and "
                    "map the detector's belief (from --model, or trained as `learn` does).")
    h.add_argument("--seed", type=_SEED, default=0, help="seed of the run and the scene (0)")
    h.add_argument("--model", metavar="MODEL.npz", help="a detector saved by `learn --save`")
    h.add_argument("--out", metavar="FILE.png", help="write the heatmap overlays (Fig. 9)")
    h.add_argument("--json", action="store_true", help="print grid, iou, on_mean, off_mean")
    h.add_argument("--configs", type=_positive, default=30,
                   help="stove configurations to train on first without --model (30)")
    h.add_argument("--no-progress", "--quiet", action="store_true", help="no progress bar")
    _board_args(h)
    h.set_defaults(handler=_cmd_heatmap)
