"""``reflexsim heatmap``: the thought-experiment heatmap of the learned belief (Fig. 9).

``heatmap --model model.npz`` maps the belief of a detector saved by ``learn --save`` without
retraining; without it, it trains as ``learn`` does first.
"""

from __future__ import annotations

import argparse
import json

from .checks import check_writable
from .learn import (
    CONFIGS,
    SEED,
    board_options,
    check_size,
    exploration_option,
    sensor_from_args,
)
from .options import add_json_option, add_plot_option, add_quiet_option, path_text, png, wrote

__all__ = ["register"]


def _cmd_heatmap(args: argparse.Namespace) -> int:
    if args.plot:
        check_writable(png(args.plot), "--plot")
    from ..learn.classifier import ThinDetector
    from ..learn.experiments import evaluate_heatmap, heatmap_panels, train

    sensor = sensor_from_args(args)
    run = None
    if args.model:
        detector = ThinDetector.load(args.model)
    else:
        check_size(args, sensor)
        run, detector = train(args.seed, args.configs, sensor=sensor,
                              progress=not args.no_progress, exploration=args.exploration)
    if args.plot:
        from ..learn.plots import plot_heatmaps

        items, heat, score = heatmap_panels(detector, args.seed, sensor, run)
        wrote(plot_heatmaps(items, png(args.plot), sensor))
    else:
        _, heat, score, _ = evaluate_heatmap(detector, args.seed, sensor)
    doc = {"grid": [[round(float(v), 6) for v in row] for row in heat.grid], **score}
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"seed {args.seed}: IoU {score['iou']:.3f}, hot-plate mean {score['on_mean']:.3f}, "
              f"other-plate mean {score['off_mean']:.3f}")
    return 0


def register(subparsers) -> None:
    """Add ``heatmap`` to the ``reflexsim`` command line."""
    h = subparsers.add_parser(
        "heatmap", help="thought-experiment heatmap of the learned belief (Fig. 9)",
        description="Paste a block cutout over a 15x15 grid of a scene with unseen objects and "
                    "map the detector's belief (from --model, or trained as `learn` does).")
    h.add_argument("--seed", type=SEED, default=0, help="seed of the run and the scene (0)")
    h.add_argument("--model", metavar="MODEL.npz", type=path_text,
                   help="a detector saved by `learn --save`")
    add_plot_option(h, "write the heatmap overlays (Fig. 9) to FILE.png", "--out")
    add_json_option(h, "print grid, iou, on_mean, off_mean")
    h.add_argument("--configs", type=CONFIGS, default=30,
                   help="stove configurations to train on first without --model (30)")
    exploration_option(h)
    add_quiet_option(h, "--no-progress")
    board_options(h)
    h.set_defaults(handler=_cmd_heatmap)
