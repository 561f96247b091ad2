"""The pain label: what the gripper's reflex says about an object it picked (paper, Alg. 1, l. 16).

A pick is one run of the reflex board simulation (the behavioural engine, firmware brain
included) with ``scenario.object_temp_c`` set to the picked object's true temperature; the
object was hot iff that run's event log holds a ``reflex.fired`` event. The label therefore
comes from the event stream, exactly as it would from the real board over serial: whatever the
board's parameters make of a temperature (a threshold set too high, a thermal lag too slow for
the grasp time) is what the learner feels.

Runs are batched and memoised by temperature: a batch of picks simulates each distinct new
temperature once, and the scene generator draws temperatures on a grid so that a whole
learning run needs only a handful of simulations.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..events import EventLog
from ..params import BoardParams, with_value

__all__ = ["PAIN_KIND", "PickResult", "PainSensor"]

#: The event kind that is the pain label.
PAIN_KIND = "reflex.fired"


@dataclass(frozen=True, slots=True)
class PickResult:
    """Outcome of picking an object at ``temp_c``: ``pain`` and when the reflex fired (s)."""

    temp_c: float
    pain: bool
    fired_s: float | None


def _engine_events(board: BoardParams) -> EventLog:
    from ..engine import simulate  # the engine pulls in the brain model: import on first use

    return simulate(board, brain=True, record=False).events


class PainSensor:
    """Pain labels of picks from the reflex board simulation, memoised by temperature.

    Parameters
    ----------
    board : BoardParams, optional
        The board (defaults). Only ``scenario.object_temp_c`` is changed per pick.
    events_of : callable, optional
        ``events_of(board) -> EventLog``; defaults to the behavioural engine's
        :func:`~reflexsim.engine.simulate`. (Replaceable only to unit-test the memoisation.)
    """

    __slots__ = ("_board", "_events_of", "_cache", "runs")

    def __init__(self, board: BoardParams | None = None, *,
                 events_of: Callable[[BoardParams], EventLog] | None = None) -> None:
        self._board = board or BoardParams()
        self._events_of = events_of or _engine_events
        self._cache: dict[float, PickResult] = {}
        #: Number of simulations run so far.
        self.runs = 0

    @property
    def board(self) -> BoardParams:
        return self._board

    def picks(self, temps_c: Sequence[float]) -> list[PickResult]:
        """Pick results for a batch of object temperatures (°C), in order."""
        keys = [float(t) for t in temps_c]
        for t in dict.fromkeys(keys):  # distinct, in first-seen order
            if t not in self._cache:
                events = self._events_of(with_value(self._board, "scenario.object_temp_c", t))
                self.runs += 1
                fired = events.first(PAIN_KIND)
                self._cache[t] = PickResult(t, fired is not None,
                                            None if fired is None else fired.t_s)
        return [self._cache[t] for t in keys]

    def pain(self, temps_c: Sequence[float]) -> list[bool]:
        """Whether each pick hurt: a ``reflex.fired`` event in its simulation."""
        return [r.pain for r in self.picks(temps_c)]
