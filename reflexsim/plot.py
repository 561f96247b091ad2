"""Figures: the race of the paper's Fig. 4 (finger positions and the signals behind them), and
the waveform overlays of solver verification and validation.

Every figure is a :class:`matplotlib.figure.Figure` made directly (no :mod:`matplotlib.pyplot`,
no global state): importing this module or drawing with it never changes the caller's
backend, and matplotlib itself is imported only when a figure is made.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .race import RaceResult

__all__ = ["race_figure", "plot_race", "overlay_figure", "plot_overlays", "save_figure"]

REFLEX_COLOUR = "#1b7837"  # green, as the paper's Fig. 4
BRAIN_COLOUR = "#7f0000"  # maroon


def _window(race: RaceResult) -> tuple[float, float]:
    t_end = min(float(race.reflex_run.trace.t_s[-1]), float(race.brain_run.trace.t_s[-1]))
    starts = [t for t in (race.reflex.trip_s, race.brain.trip_s, race.reflex.drive_s)
              if t is not None]
    ends = [t for t in (race.reflex.release_s, race.brain.release_s) if t is not None]
    if not starts:
        return 0.0, t_end
    t0 = min(starts)
    t1 = max(ends) if ends else t0 + 0.2
    span = max(t1 - t0, 1e-3)
    return max(0.0, t0 - 0.25 * span), min(t_end, t1 + 0.6 * span)


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` (its folder made; format from the suffix); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def plot_race(race: RaceResult, path: str | Path) -> Path:
    """Draw :func:`race_figure` into ``path`` (PNG); returns the path."""
    return save_figure(race_figure(race), path)


def race_figure(race: RaceResult) -> Figure:
    """Fig. 4 and the signals behind it.

    Panels: finger positions of both paths (each finger at ±gap/2) with event markers; the
    divider against the comparator threshold; Q and Q̄; motor voltage; motor current. Time is
    in ms from the reflex's comparator trip (or the first detection).
    """
    t0, t1 = _window(race)
    ref = race.reflex.trip_s if race.reflex.trip_s is not None else (race.brain.trip_s or 0.0)
    runs = (("reflex", race.reflex_run, REFLEX_COLOUR), ("brain only", race.brain_run,
                                                         BRAIN_COLOUR))
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 11))
    axes = fig.subplots(5, 1, sharex=True,
                        gridspec_kw={"height_ratios": [3, 1.4, 1.2, 1.2, 1.2]})
    ax = axes[0]
    for label, run, colour in runs:
        tr = run.trace.window(t0, t1)
        ms = (tr.t_s - ref) * 1e3
        half = tr["gap_m"] * 500.0  # finger position (mm) = ±gap/2
        ax.plot(ms, half, color=colour, label=f"{label}: fingers")
        ax.plot(ms, -half, color=colour)
    w = race.params.scenario.object_width_m * 500.0
    c = (race.params.scenario.object_width_m + race.params.scenario.release_clearance_m) * 500
    ax.axhspan(-w, w, color="0.85", label="object")
    ax.axhline(c, color="0.5", ls=":", lw=1, label="release clearance")
    ax.axhline(-c, color="0.5", ls=":", lw=1)
    for name, times, colour in (("reflex", race.reflex, REFLEX_COLOUR),
                                ("brain", race.brain, BRAIN_COLOUR)):
        for key, marker in (("trip_s", "v"), ("drive_s", "o"), ("release_s", "*")):
            t = getattr(times, key)
            if t is not None:
                ax.plot((t - ref) * 1e3, c + 2.0, marker=marker, color=colour, ms=8,
                        ls="none", label=f"{name} {key[:-2]}")
    motion = race.speedup_motion
    ax.set_title("Release of a hot object: reflex vs brain"
                 + (f" (motion speed-up {motion:.2f}×)" if motion else ""))
    ax.set_ylabel("finger position (mm)")
    ax.legend(loc="center right", fontsize=7, ncol=2)
    for label, run, colour in runs:
        tr = run.trace.window(t0, t1)
        ms = (tr.t_s - ref) * 1e3
        axes[1].plot(ms, tr["v_div"], color=colour, label=f"divider ({label})")
        axes[2].plot(ms, tr["v_q"], color=colour, label=f"Q ({label})")
        axes[3].plot(ms, tr["v_motor"], color=colour, lw=0.8, label=label)
        axes[4].plot(ms, tr["i_motor"], color=colour, lw=0.8, label=label)
    tr = race.reflex_run.trace.window(t0, t1)
    axes[1].plot((tr.t_s - ref) * 1e3, tr["v_threshold"], color="k", ls="--", lw=1,
                 label="comparator threshold")
    axes[2].plot((tr.t_s - ref) * 1e3, tr["v_qbar"], color=REFLEX_COLOUR, ls=":",
                 label="Q̄ (reflex)")
    for a, lab in zip(axes[1:], ("divider (V)", "555 output (V)", "motor voltage (V)",
                                 "motor current (A)"), strict=True):
        a.set_ylabel(lab)
        a.legend(loc="upper left", fontsize=7)
        a.grid(alpha=0.3)
    axes[0].grid(alpha=0.3)
    axes[-1].set_xlabel("time from the comparator trip (ms)")
    fig.tight_layout()
    return fig


def overlay_figure(block: str, items, prefix: str = "verify") -> Figure:
    """One block's waveforms: behavioural (solid) and reference (dashed), one panel per signal.

    Parameters
    ----------
    block : str
        Block or part name (the title).
    items : sequence of overlays
        Objects with ``t_behavioural``, ``behavioural``, ``t_spice``, ``spice``, ``signal``,
        ``unit`` and ``x_label`` (:class:`reflexsim.spice.checks.Overlay`).
    prefix : {"verify", "validate"}
        Which comparison it is (titles and the reference's label).
    """
    from matplotlib.figure import Figure

    other = "ngspice (same equations)" if prefix == "verify" else "reference"
    fig = Figure(figsize=(8, 2.8 * len(items)))
    axes = fig.subplots(len(items), 1, squeeze=False)
    for ax, o in zip(axes[:, 0], items, strict=True):
        ax.plot(o.t_behavioural, o.behavioural, label="behavioural", lw=1.6)
        ax.plot(o.t_spice, o.spice, "--", label=other, lw=1.2)
        ax.set_ylabel(f"{o.signal} [{o.unit}]")
        ax.set_xlabel(o.x_label)
        ax.legend(loc="best")
    fig.suptitle(f"{'solver verification' if prefix == 'verify' else 'validation'}: {block}")
    fig.tight_layout()
    return fig


def plot_overlays(result, folder: str | Path, prefix: str = "verify") -> list[Path]:
    """One PNG per block of ``result`` (a verification or validation result, its
    ``overlays``) in ``folder`` (made), named ``{prefix}_{block}.png``; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    by_block: dict[str, list] = {}
    for o in result.overlays:
        by_block.setdefault(o.block, []).append(o)
    return [save_figure(overlay_figure(block, items, prefix), folder / f"{prefix}_{block}.png")
            for block, items in by_block.items()]
