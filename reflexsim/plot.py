"""Figures: the race of the paper's Fig. 4 (finger positions and the signals behind them)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402

from .race import RaceResult  # noqa: E402

__all__ = ["plot_race"]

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


def plot_race(race: RaceResult, path: str | Path) -> Path:
    """Draw Fig. 4 and the signals behind it into ``path`` (PNG); returns the path.

    Panels: finger positions of both paths (each finger at ±gap/2) with event markers; the
    divider against the comparator threshold; Q and Q̄; motor voltage; motor current. Time is
    in ms from the reflex's comparator trip (or the first detection).
    """
    t0, t1 = _window(race)
    ref = race.reflex.trip_s if race.reflex.trip_s is not None else (race.brain.trip_s or 0.0)
    runs = (("reflex", race.reflex_run, REFLEX_COLOUR), ("brain only", race.brain_run,
                                                         BRAIN_COLOUR))
    fig, axes = plt.subplots(5, 1, figsize=(9, 11), sharex=True,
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
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
