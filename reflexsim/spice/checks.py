"""The records of a solver-verification run: one compared metric (:class:`Check`) and one
pair of waveforms for a plot (:class:`Overlay`). Both the part checks
(:mod:`.verification`) and the whole-board check (:mod:`.board_check`) build them; this
module imports neither (no cycle). :class:`Report` holds a run's checks and overlays, for
solver verification and validation alike."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Check", "Overlay", "Report"]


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
    """A behavioural curve and its reference (ngspice, a device-level netlist or a published
    table), for plots; ``x`` is time unless ``x_label`` says otherwise."""

    block: str
    signal: str
    unit: str
    t_behavioural: np.ndarray
    behavioural: np.ndarray
    t_spice: np.ndarray
    spice: np.ndarray
    x_label: str = "t [s]"


@dataclass(frozen=True, slots=True)
class Report:
    """The checks and overlays of one run (solver verification or validation).

    Parameters
    ----------
    checks : sequence
        Records with ``passed`` and ``to_dict()`` (:class:`Check`, or
        :class:`~reflexsim.spice.validate.ValidationCheck`).
    overlays : sequence
        Waveform pairs for the plots.
    kind, description : str, optional
        What the run is, written at the top of :meth:`to_dict` when given.
    """

    checks: Sequence[Any]
    overlays: Sequence[Any]
    kind: str | None = None
    description: str | None = None

    @property
    def all_pass(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_dict(self) -> dict:
        head = {"kind": self.kind, "description": self.description} if self.kind else {}
        return {**head, "checks": [c.to_dict() for c in self.checks], "all_pass": self.all_pass}
