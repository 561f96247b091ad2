"""The records of a solver-verification run: one compared metric (:class:`Check`) and one
pair of waveforms for a plot (:class:`Overlay`). Both the part checks
(:mod:`.verification`) and the whole-board check (:mod:`.board_check`) build them; this
module imports neither (no cycle)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Check", "Overlay"]


@dataclass(frozen=True, slots=True)
class Check:
    """One compared metric."""

    block: str
    metric: str
    behavioural: float
    spice: float
    error: float
    tolerance: float
    unit: str

    @property
    def passed(self) -> bool:
        return math.isfinite(self.error) and self.error <= self.tolerance

    def to_dict(self) -> dict:
        return {"block": self.block, "metric": self.metric, "behavioural": self.behavioural,
                "spice": self.spice, "error": self.error, "tolerance": self.tolerance,
                "unit": self.unit, "pass": self.passed}


@dataclass(frozen=True, slots=True)
class Overlay:
    """A behavioural and a SPICE waveform of one signal, for plots."""

    block: str
    signal: str
    unit: str
    t_behavioural: np.ndarray
    behavioural: np.ndarray
    t_spice: np.ndarray
    spice: np.ndarray
