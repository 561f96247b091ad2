"""One simulation of a board with the behavioural brain (:func:`simulate`).

This sits above the generic solver (:mod:`reflexsim.engine`), the paper's board
(:mod:`reflexsim.board`) and the brain (:mod:`reflexsim.brain`), which import none of each
other upwards.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from .board import paper_board
from .brain import BehaviouralBrain
from .engine import SimResult, Simulator, run
from .hybrid import Board
from .params import BoardParams

__all__ = ["simulate", "Simulator"]


def simulate(p: BoardParams | None = None, *, brain: bool = True, record: bool = True,
             until: Literal["settled", "duration"] = "settled",
             board: Callable[[BoardParams], Board] = paper_board) -> SimResult:
    """Simulate a board with the behavioural brain.

    Parameters
    ----------
    p : BoardParams, optional
        Parameters (defaults if omitted). ``p.hbridge.override_enabled`` connects the reflex.
    brain : bool
        Run the behavioural firmware brain; without it the MCU pins hold the grip (brake).
    record : bool
        Record the trace.
    until : {"settled", "duration"}
        ``"settled"``: stop once nothing can happen any more (see
        :func:`reflexsim.engine.run`), at the latest at ``p.scenario.duration_s``;
        ``"duration"``: simulate the whole ``duration_s``.
    board : callable, optional
        Builds the board from ``p`` (default: the paper's, :func:`reflexsim.board.paper_board`);
        a variant's builder simulates the variant.

    Returns
    -------
    SimResult
    """
    if until not in ("settled", "duration"):
        raise ValueError(f"until must be 'settled' or 'duration', not {until!r}")
    p = p or BoardParams()
    sim = Simulator(board(p), record=record)
    return run(sim, BehaviouralBrain(p) if brain else None, p.scenario.duration_s,
               settle=until == "settled")
