"""ADC values over a stretch of the board's known trajectory, as cycle intervals the shim can
serve without stopping the MCU (:meth:`reflexsim.mcu.simavr.Mcu.load_schedule`).

Between two board events the bead temperature follows one first-order flow, so it is
monotone in time, and so is the divider voltage (monotone in temperature) and the ADC code
(monotone in voltage). Two cycles whose codes are equal therefore enclose only that code:
every sample-and-hold instant between them reads it. :func:`adc_schedule` evaluates the
exact value the co-simulation raises at a sample (:func:`sample_millivolts`: the
simulator's prediction, the datasheet code, simavr's millivolts) on a grid, refines the
grid around each code change, and returns the runs of equal value as intervals; the
instants left between runs (a few cycles wide around each code change) are served by the
host one by one, exactly as before. A grid whose values are not monotone (a trajectory
this reasoning does not cover) gives no schedule.
"""

from __future__ import annotations

import numpy as np

from .simavr import ADC_FULL_CODE, ADC_STEPS

__all__ = ["adc_schedule", "sample_millivolts", "GRID_POINTS", "REFINE_POINTS", "REFINE_LEVELS"]

#: Points of the first grid over the stretch.
GRID_POINTS = 512
#: Points added inside each grid gap that holds a code change, per refinement level.
REFINE_POINTS = 15
#: Refinement levels: a code change ends up inside a gap of about
#: ``span / GRID_POINTS / (REFINE_POINTS + 1) ** REFINE_LEVELS`` cycles.
REFINE_LEVELS = 3


def sample_millivolts(sim, cycles: np.ndarray, freq_hz: int, vref_mv: int) -> np.ndarray | None:
    """Millivolts (simavr's scale) the co-simulation raises at sample instants ``cycles``
    (MCU cycles): the board's predicted divider voltage there, as the datasheet code
    ``⌊V · 1024 / V_ref⌋`` (clipped to 0..1023) raised on simavr's ``mV · 1023 / V_ref``
    scale (:func:`reflexsim.mcu.simavr.simavr_millivolts`, element by element).

    Returns None if a voltage is not finite.
    """
    t = np.asarray(cycles, dtype=np.int64) / freq_hz
    temp = sim.predict_temp_c(t)
    v = np.asarray(sim.board.divider_v(temp), dtype=float)
    if not np.all(np.isfinite(v)):
        return None
    code = np.clip(np.floor(v * float(ADC_STEPS) / (vref_mv / 1000.0)), 0, ADC_FULL_CODE)
    return -((-code.astype(np.int64) * vref_mv) // ADC_FULL_CODE)


def adc_schedule(sim, c0: int, c1: int, freq_hz: int, vref_mv: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Intervals ``[lo_k, hi_k]`` of cycles in ``[c0, c1]`` where every sample reads
    ``mv_k`` millivolts (:func:`sample_millivolts`), for the trajectory ``sim`` predicts
    now; None when the values are not finite or not monotone."""
    pts = np.unique(np.linspace(c0, c1, GRID_POINTS).astype(np.int64))
    mv = sample_millivolts(sim, pts, freq_hz, vref_mv)
    if mv is None:
        return None
    frac = np.arange(1, REFINE_POINTS + 1) / (REFINE_POINTS + 1)
    for _ in range(REFINE_LEVELS):
        d = np.flatnonzero((mv[1:] != mv[:-1]) & (np.diff(pts) > 1))
        if d.size == 0:
            break
        # Each row lies in [pts[d], pts[d + 1]) and is non-decreasing: dropping the left
        # end and repeats leaves new cycles, sorted, none already on the grid.
        left = pts[d, None]
        rows = (left + np.diff(pts)[d, None] * frac[None, :]).astype(np.int64)
        keep = rows > np.concatenate((left, rows[:, :-1]), axis=1)
        new = rows[keep]
        if new.size == 0:
            break
        mv_new = sample_millivolts(sim, new, freq_hz, vref_mv)
        if mv_new is None:
            return None
        pts_all = np.concatenate((pts, new))
        order = np.argsort(pts_all, kind="stable")
        pts, mv = pts_all[order], np.concatenate((mv, mv_new))[order]
    step = np.diff(mv)
    if not (np.all(step >= 0) or np.all(step <= 0)):
        return None
    change = np.flatnonzero(step != 0)
    starts = np.concatenate(([0], change + 1))
    ends = np.concatenate((change, [pts.size - 1]))
    return pts[starts], pts[ends], mv[starts]
