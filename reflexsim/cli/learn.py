"""``reflexsim learn``: the paper's Algorithm 1 (Figs. 7-8), one seed or many.

It takes the board as every command does (``--params FILE.toml``, ``--set
SECTION.FIELD=VALUE``) and the grasp duration (``--grasp S``): pain is the reflex of that
board on a grasp of that length. ``learn --save model.npz`` keeps the trained detector. The
experiments live in :mod:`reflexsim.learn.experiments`; this module parses and prints.
"""

from __future__ import annotations

import argparse
import json
import sys

from .checks import SEED_MAX, check_work, check_writable, number
from .options import (
    add_json_option,
    add_plot_option,
    add_quiet_option,
    board_from_args,
    common,
    path_text,
    png,
)

__all__ = ["register", "board_options", "check_size", "sensor_from_args", "positive_int", "SEED",
           "EXECUTORS", "EXPLORATIONS", "exploration_option", "CONFIGS", "CONFIGS_MAX"]

#: ``--exploration`` choices (:attr:`reflexsim.learn.loop.LoopParams.exploration`).
EXPLORATIONS = ("uniform", "uncertainty")

#: Where ``--seeds`` runs (:func:`reflexsim.learn.seeds.open_executor` checks the same names).
EXECUTORS = ("serial", "thread", "process", "dask")


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


#: Most ``--configs`` (:attr:`reflexsim.learn.loop.LoopParams.configs`' upper end).
CONFIGS_MAX = 10000
#: ``--configs``: stove configurations, 1 to :data:`CONFIGS_MAX`.
CONFIGS = number("configurations", 1, CONFIGS_MAX, integer=True)

#: Seeds: any non-negative integer numpy accepts (printable in JSON).
SEED = number("", 0, SEED_MAX, integer=True)

#: Runs from this many configurations on are timed first (a pilot run).
LEARN_ESTIMATE_FROM = 300
#: Longest learning run started without confirmation (s).
LEARN_MAX_SECONDS = 3600.0
#: Most workers ``--jobs`` may ask for (as ``montecarlo --jobs``).
MAX_WORKERS = 4096


def _grasp_s(args: argparse.Namespace) -> float:
    """``--grasp`` (s), or the pain sensor's default grasp."""
    if args.grasp is not None:
        return args.grasp
    from ..learn.pain import GRASP_S

    return GRASP_S


def sensor_from_args(args: argparse.Namespace):
    from ..learn.pain import PainSensor

    return PainSensor(board_from_args(args), _grasp_s(args))


def check_size(args: argparse.Namespace, sensor=None, seeds: range | None = None) -> None:
    """Refuse ``--configs`` outside its range, and a long run beyond an hour unless
    confirmed: a short pilot of one seed (a lower bound), times the ``seeds`` (``--seeds``)
    over the workers that run them at once."""
    import os

    from ..errors import ParameterError, UserError
    from ..learn.experiments import estimate_learning_seconds
    from ..learn.loop import LoopParams

    try:
        LoopParams(configs=args.configs)  # its range first, before any pilot
    except ParameterError as exc:
        raise UserError(f"--configs: {exc.message}") from None
    n_seeds = len(seeds) if seeds is not None else 1
    if n_seeds * args.configs < LEARN_ESTIMATE_FROM:
        return
    cores = os.cpu_count() or 1
    workers = 1 if seeds is None or args.executor == "serial" else \
        max(1, min(args.jobs or cores, cores, n_seeds))
    first = seeds.start if seeds is not None else args.seed
    secs = estimate_learning_seconds(first, args.configs, sensor) * n_seeds / workers
    what = f"{args.command} --configs {args.configs}"
    if seeds is not None:
        what = f"{args.command} --seeds {args.seeds} --configs {args.configs}"
    check_work(what, secs, 0.0, max_seconds=LEARN_MAX_SECONDS, max_bytes=float("inf"))
    print(f"reflexsim: {what}: estimated at least {secs:.3g} s", file=sys.stderr)


def _grasp(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not 0.0 < v <= 1e4:
        raise argparse.ArgumentTypeError(f"grasp duration must be in (0, 1e4] s, got {v:g}")
    return v


def board_options(p: argparse.ArgumentParser) -> None:
    """The board (``--params``, ``--set``) and ``--grasp`` of ``learn`` and ``heatmap``."""
    common(p)
    p.add_argument("--grasp", type=_grasp, default=None, metavar="S",
                   help="duration of a grasp's contact, s (default: the pain sensor's, "
                        "reflexsim.learn.pain.GRASP_S)")


def exploration_option(p: argparse.ArgumentParser) -> None:
    """``--exploration``: which objects eq. (3) explores."""
    p.add_argument("--exploration", choices=EXPLORATIONS, default="uniform",
                   help="which objects the epsilon-greedy step explores: uniform (each with "
                        "probability epsilon, the paper) or uncertainty (as many, drawn with "
                        "weights peaking at the decision threshold)")


def _cmd_learn(args: argparse.Namespace) -> int:
    for opt in ("plot", "fig8"):
        if getattr(args, opt):
            check_writable(png(getattr(args, opt)), f"--{opt}")
    if args.save:
        check_writable(args.save, "--save")
    if args.seeds is not None:
        return _cmd_learn_seeds(args)
    from ..learn.experiments import train

    sensor = sensor_from_args(args)
    check_size(args, sensor)
    run, detector = train(args.seed, args.configs, sensor=sensor, progress=not args.no_progress,
                          exploration=args.exploration)
    if args.save:
        detector.save(args.save)
        print(f"wrote {args.save}", file=sys.stderr)
    if args.plot:
        from ..learn.plots import plot_learning

        print(f"wrote {png(plot_learning(run, png(args.plot)))}", file=sys.stderr)
    if args.fig8:
        from ..learn.plots import plot_augmentations

        if run.example is None:
            print("reflexsim: warning: no training happened; no Fig. 8", file=sys.stderr)
        else:
            print(f"wrote {png(plot_augmentations(run, png(args.fig8)))}", file=sys.stderr)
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
    from ..learn.loop import LoopParams
    from ..learn.pain import PainSensor
    from ..learn.seeds import SeedTask, open_executor, parse_seed_range, run_seeds, summarise

    seeds = parse_seed_range(args.seeds)
    board = board_from_args(args)
    grasp = _grasp_s(args)
    sensor = PainSensor(board, grasp)  # validates the grasp before any worker starts
    check_size(args, sensor, seeds)
    loop = LoopParams(exploration=args.exploration)
    tasks = [SeedTask(s, args.configs, board, grasp, loop) for s in seeds]
    with open_executor(args.executor, args.jobs) as ex:
        results = run_seeds(tasks, ex)
    summary = summarise(results)
    if args.plot:
        from ..learn.plots import plot_seeds

        print(f"wrote {png(plot_seeds(summary, png(args.plot)))}", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"{summary['seeds']} seeds: perfect latter half on "
              f"{summary['perfect_latter_half']} ({summary['share_perfect_latter_half']:.1%}), "
              f"within one on {summary['latter_half_within_1']} "
              f"({summary['share_latter_half_within_1']:.1%})")
    return 0


def register(subparsers) -> None:
    """Add ``learn`` to the ``reflexsim`` command line."""
    p = subparsers.add_parser(
        "learn", help="learn hot objects from pain (the paper's Algorithm 1, Figs. 7-8)",
        description="Run the epsilon-greedy iterative learning process over random stove "
                    "configurations; pain labels come from simulating each grasp on the board.")
    p.add_argument("--configs", type=CONFIGS, default=30, help="stove configurations (30)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of everything random (0)")
    p.add_argument("--seeds", metavar="A:B",
                   help="run seeds A..B-1 and report the share with a perfect latter half")
    p.add_argument("--executor", choices=EXECUTORS, default="serial",
                   help="where --seeds runs (serial; thread, process: pools; dask: a "
                        "LocalCluster)")
    p.add_argument("--jobs", type=number("workers", 0, MAX_WORKERS, integer=True), default=0,
                   metavar="N",
                   help="workers of the executor (0: one per core)")
    add_json_option(p, "print the run (or the summary) as JSON")
    add_plot_option(p, "write Fig. 7 (or, with --seeds, the per-seed figure) to FILE.png")
    exploration_option(p)
    p.add_argument("--fig8", metavar="FILE.png", type=path_text,
                   help="write Fig. 8: the first training's augmented images and labels")
    p.add_argument("--save", metavar="MODEL.npz", type=path_text, help="save the trained detector")
    add_quiet_option(p, "--no-progress")
    board_options(p)
    p.set_defaults(handler=_cmd_learn)
