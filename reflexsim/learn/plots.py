"""Figures 7, 8 and 9 of the paper from a learning run and its heatmaps, and the many-seed
summary of ``reflexsim learn --seeds``.

Each figure is a :class:`matplotlib.figure.Figure` made directly (no :mod:`matplotlib.pyplot`):
importing this module or drawing with it never changes the caller's backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

from .augment import Augmentation
from .heatmap import HEAT_THRESHOLD, Heatmap
from .loop import LearningRun
from .scenes import Scene

__all__ = ["plot_learning", "plot_heatmaps", "plot_augmentations", "plot_seeds"]


def _series(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def plot_learning(run: LearningRun, path: str | Path) -> Path:
    """Fig. 7 (a–d) and Fig. 8 (losses) of one run, as one PNG."""
    recs = run.records
    k = np.arange(1, len(recs) + 1)
    fig = Figure(figsize=(8, 11))
    axes = fig.subplots(5, 1, sharex=True,
                        gridspec_kw={"height_ratios": [0.6, 1, 1.3, 1.3, 1.3]})
    a, b, c, d, e = axes
    trained = np.array([r.trained for r in recs])
    a.vlines(k[trained], 0, 1, color="tab:green")
    a.set_yticks([])
    a.set_ylabel("a) retrain")
    b.step(k, [r.epsilon for r in recs], where="mid", color="tab:purple")
    b.set_ylabel("b) ε")
    b.set_ylim(0, 1.05)
    c.plot(k, [r.error_applied for r in recs], "o-", color="tab:blue",
           label="|R − R_pred(a)| applied")
    c.plot(k, [r.error_opt for r in recs], "s-", color="tab:orange",
           label="|R − R_pred(a*)| optimal")
    c.plot(k, [r.R for r in recs], ":", color="grey", label="R (best reward)")
    c.set_ylabel("c) reward error")
    c.legend(fontsize=7, loc="upper right")
    d.plot(k, _series([r.tp_confidence for r in recs]), "o-", color="tab:red",
           label="true positives")
    d.plot(k, _series([r.fp_confidence for r in recs]), "x", color="black",
           label="false positives")
    d.set_ylim(0, 1.05)
    d.set_ylabel("d) confidence")
    d.legend(fontsize=7, loc="lower right")
    fits = [(r.index + 1, r.fit) for r in recs if r.fit is not None]
    if fits:
        xs = [x for x, _ in fits]
        e.semilogy(xs, [f.train_loss for _, f in fits], "o-", label="train (min)")
        e.semilogy(xs, [f.val_loss for _, f in fits], "s-", label="validation (min)")
        e.legend(fontsize=7)
    e.set_ylabel("Fig. 8: BCE loss")
    e.set_xlabel("stove configuration")
    fig.suptitle(f"Iterative learning, seed {run.seed}: latter half perfect "
                 f"{run.latter_half_perfect}/{len(recs) - len(recs) // 2}, "
                 f"hot picks {run.hot_picks_total}")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path


def _overlay(ax, scene: Scene, heat: Heatmap, title: str, plate_hot) -> Any:
    ax.imshow(scene.image)
    im = ax.imshow(heat.pixels, cmap="inferno", alpha=0.55, vmin=0.0, vmax=1.0)
    ax.contour(heat.pixels, levels=[HEAT_THRESHOLD], colors="cyan", linewidths=0.8)
    for p, hot in zip(scene.plates, plate_hot, strict=True):
        ax.add_patch(Circle((p.cx, p.cy), p.radius_px, fill=False, lw=0.9,
                                ls="-" if hot else "--", color="white"))
    ax.set_title(title, fontsize=8)
    ax.set_axis_off()
    return im


def plot_heatmaps(items: Sequence[tuple[Scene, Heatmap, str]], path: str | Path,
                  plate_hot, columns: int = 3) -> Path:
    """Fig. 9: heatmap overlays with a colour bar (belief) and a legend: plates whose grasp
    hurts on the board solid, the others dashed; cyan the robot's refusal line
    (belief :data:`~.heatmap.HEAT_THRESHOLD`).

    ``plate_hot`` is a callable of a plate temperature (°C), e.g. a :class:`~.pain.PainSensor`.
    """
    n = len(items)
    cols = min(columns, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(3.6 * cols + 0.8, 2.9 * rows + 0.5))
    axes = fig.subplots(rows, cols, squeeze=False)
    im = None
    for ax, (scene, heat, title) in zip(axes.ravel(), items, strict=False):
        im = _overlay(ax, scene, heat, title, [bool(plate_hot(p.temp_c)) for p in scene.plates])
    for ax in axes.ravel()[n:]:
        ax.set_axis_off()
    fig.tight_layout(rect=(0.0, 0.06, 0.92, 1.0))
    cax = fig.add_axes((0.93, 0.15, 0.015, 0.7))
    if im is not None:
        fig.colorbar(im, cax=cax, label="belief P(hot)")
    handles = [Line2D([], [], color="grey", lw=1.2, ls="-", label="plate: grasp hurts (board)"),
               Line2D([], [], color="grey", lw=1.2, ls="--", label="plate: grasp does not hurt"),
               Line2D([], [], color="cyan", lw=1.2,
                      label=f"belief {HEAT_THRESHOLD:.2f}: the robot leaves it")]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path


def _aug_text(a: Augmentation) -> str:
    flip = {(False, False): "no flip", (True, False): "flip x", (False, True): "flip y",
            (True, True): "flip xy"}[(a.flip_x, a.flip_y)]
    return f"rot {a.angle_deg:+.1f}°, scale {a.scale:.3f}, {flip}"


def plot_augmentations(run: LearningRun, path: str | Path, columns: int = 5) -> Path:
    """Fig. 8: the images of the run's first training (one configuration) with their labels
    (red: l_hot, blue: cold) and each image's Table I augmentation and split."""
    if run.example is None:
        raise ValueError("the run never trained: no augmented images to show")
    index, images, augs = run.example
    n = len(images)
    cols = min(columns, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(2.6 * cols, 2.25 * rows + 0.4))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, t, a in zip(axes.ravel(), images, augs, strict=False):
        ax.imshow(t.image)
        for boxes, colour in ((t.hot, "red"), (t.cold, "deepskyblue")):
            for b in boxes:
                ax.add_patch(Rectangle((b.x0 - 2, b.y0 - 2), b.width + 4, b.height + 4,
                                           fill=False, lw=1.6, color=colour))
        ax.set_title(f"{t.split}: {_aug_text(a)}", fontsize=6.5)
        ax.set_axis_off()
    for ax in axes.ravel()[n:]:
        ax.set_axis_off()
    handles = [Line2D([], [], color="red", lw=1.2, label="l_hot (grasp hurt)"),
               Line2D([], [], color="deepskyblue", lw=1.2, label="not hot (negative)")]
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(f"Fig. 8: seed {run.seed}, configuration {index + 1}: {n} augmented images "
                 "(Table I)", fontsize=9)
    fig.tight_layout(rect=(0.0, 0.05, 1.0, 0.97))
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path


def plot_seeds(summary: dict, path: str | Path) -> Path:
    """Latter-half perfect configurations per seed, and their histogram over seeds."""
    rows = summary["per_seed"]
    seeds = [r["seed"] for r in rows]
    got = [r["latter_half_perfect"] for r in rows]
    of = max((r["of"] for r in rows), default=0)
    fig = Figure(figsize=(10, 3.4))
    a, b = fig.subplots(1, 2, gridspec_kw={"width_ratios": [2.2, 1]})
    a.bar(seeds, got, color=["tab:green" if g == of else "tab:orange" for g in got])
    a.axhline(of, color="grey", lw=0.8, ls=":")
    a.set_xlabel("seed")
    a.set_ylabel(f"latter half perfect (of {of})")
    b.hist(got, bins=np.arange(-0.5, of + 1.5, 1.0), color="tab:blue")
    b.set_xlabel("latter half perfect")
    b.set_ylabel("seeds")
    fig.suptitle(f"{summary['seeds']} seeds: perfect latter half on "
                 f"{summary['perfect_latter_half']} "
                 f"({summary['share_perfect_latter_half']:.0%})", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path
