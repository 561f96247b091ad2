"""Figures 7, 8 and 9 of the paper from a learning run and its heatmaps (matplotlib, Agg)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .heatmap import HEAT_THRESHOLD, Heatmap  # noqa: E402
from .loop import LearningRun  # noqa: E402
from .scenes import Scene  # noqa: E402

__all__ = ["plot_learning", "plot_heatmaps"]


def _series(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def plot_learning(run: LearningRun, path: str | Path) -> Path:
    """Fig. 7 (a–d) and Fig. 8 (losses) of one run, as one PNG."""
    recs = run.records
    k = np.arange(1, len(recs) + 1)
    fig, axes = plt.subplots(5, 1, figsize=(8, 11), sharex=True,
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
    plt.close(fig)
    return path


def _overlay(ax, scene: Scene, heat: Heatmap, title: str) -> None:
    ax.imshow(scene.image)
    ax.imshow(heat.pixels, cmap="inferno", alpha=0.55, vmin=0.0, vmax=1.0)
    ax.contour(heat.pixels, levels=[HEAT_THRESHOLD], colors="cyan", linewidths=0.8)
    for p in scene.plates:
        ax.add_patch(plt.Circle((p.cx, p.cy), p.radius_px, fill=False, lw=0.8,
                                ls="-" if p.on else "--", color="white"))
    ax.set_title(title, fontsize=8)
    ax.set_axis_off()


def plot_heatmaps(items: Sequence[tuple[Scene, Heatmap, str]], path: str | Path,
                  columns: int = 3) -> Path:
    """Fig. 9: heatmap overlays (plates on: solid circle, off: dashed; cyan: belief 0.5)."""
    n = len(items)
    cols = min(columns, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows), squeeze=False)
    for ax, (scene, heat, title) in zip(axes.ravel(), items, strict=False):
        _overlay(ax, scene, heat, title)
    for ax in axes.ravel()[n:]:
        ax.set_axis_off()
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
