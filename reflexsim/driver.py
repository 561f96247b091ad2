"""The run loop: a simulator and its controller taking turns.

:func:`run` knows the simulator only through :class:`Stepper` (how far the board can go
before its next own event, advancing there, finishing) and the controller through
:class:`Controller` (when it acts next, acting): the engine's solver
(:class:`reflexsim.engine.Simulator`) and the controllers (the behavioural brain, the
emulated ATmega328P) meet here and nowhere else. :class:`SimResult` is what a run returns.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from typing import Any, Literal, Protocol, TypeVar

from .events import EventLog
from .trace import Trace

__all__ = ["run", "Controller", "Stepper", "SimResult", "StopReason"]

#: Why a run ended: a stop event was emitted, nothing could happen any more (``settled``), or
#: the end time was reached.
StopReason = Literal["event", "settled", "duration"]


@dataclass(frozen=True)
class SimResult:
    """Outcome of a simulation: the recorded signals and the event stream.

    Attributes
    ----------
    trace : Trace
        Recorded signals (empty when not recorded).
    events : EventLog
        The event stream.
    params : object
        Parameters simulated (the board's, e.g. a :class:`~reflexsim.params.BoardParams`).
    stopped_by : {"event", "settled", "duration"}
        Why the run ended (see :func:`run`).
    t_end_s : float
        Simulated time at which it ended (s).
    """

    trace: Trace
    events: EventLog
    params: Any
    stopped_by: StopReason = "duration"
    t_end_s: float = math.nan


class Stepper(Protocol):
    """What :func:`run` asks of a simulator (:class:`reflexsim.engine.Simulator` has it)."""

    #: Simulated time now (s).
    t_s: float
    #: How far ahead (s) a crossing is searched when nothing is scheduled.
    search_horizon_s: float
    #: The event stream.
    events: EventLog

    def next_internal_event_s(self, horizon_s: float = math.inf) -> float:
        """Time (s) of the board's next own event, if before ``horizon_s``."""

    def next_event_or_bound_s(self, horizon_s: float = math.inf) -> tuple[float, bool]:
        """The next own event ``(t, True)``, or a time before which none happens
        ``(t, False)``."""

    def advance_to(self, t_target: float) -> None:
        """Process every internal event up to ``t_target`` (s) and stop there."""

    def queue_empty(self) -> bool:
        """True when nothing is scheduled."""

    def settle_time_s(self) -> float:
        """How long (s) nothing must happen for the run to count as settled."""

    def finish(self, stopped_by: StopReason = "duration") -> SimResult:
        """The result so far."""


SimT = TypeVar("SimT", bound=Stepper)
SimT_contra = TypeVar("SimT_contra", contravariant=True)


class Controller(Protocol[SimT_contra]):
    """What drives the MCU pins of the board (of a simulator of type ``SimT_contra``)."""

    def start(self, sim: SimT_contra) -> None:
        """Called once at t = 0."""

    def next_action_s(self, sim: SimT_contra, t_limit_s: float) -> float:
        """Earliest time (s) the controller acts, given no internal event before ``t_limit_s``;
        ``inf`` for none. May look at the board's trajectory up to ``t_limit_s``. When it
        returns a time past ``t_limit_s``, :func:`run` may ask again at the same instant with
        a later limit (the board's next event known better,
        :meth:`Stepper.next_event_or_bound_s`): it goes on from where it stopped."""

    def act(self, sim: SimT_contra) -> None:
        """Act at ``sim.t_s`` (the time last returned by :meth:`next_action_s`)."""


def run(sim: SimT, controller: Controller[SimT] | None, t_end_s: float, *,
        stop_kinds: Collection[str] = (), settle: bool = False,
        start: bool = True) -> SimResult:
    """Run ``sim`` with ``controller`` until ``t_end_s`` (s), or earlier.

    Parameters
    ----------
    sim : Stepper
        The simulator (:class:`reflexsim.engine.Simulator`).
    controller : Controller or None
    t_end_s : float
        Latest end time (s).
    stop_kinds : collection of str
        Stop right after an event of one of these kinds (``stopped_by = "event"``).
    settle : bool
        Stop once nothing can happen any more (``stopped_by = "settled"``): no callback is
        pending, the controller has nothing to do, and no threshold is crossed for
        :meth:`~reflexsim.engine.Simulator.settle_time_s`.
    start : bool
        Call ``controller.start`` first (False to continue an earlier run).
    """
    sim.search_horizon_s = max(t_end_s, sim.search_horizon_s if not start else t_end_s)
    if controller is not None and start:
        controller.start(sim)
    stops = tuple(frozenset(stop_kinds))
    has = sim.events.has

    def stopped() -> bool:
        for k in stops:
            if has(k):
                return True
        return False

    while sim.t_s < t_end_s:
        if stops and stopped():
            return sim.finish("event")
        if settle and sim.queue_empty():
            # Search no further than the settling window: nothing there means nothing ever.
            quiet_to = sim.t_s + sim.settle_time_s()
            t_int = sim.next_internal_event_s(min(quiet_to, t_end_s))
            if t_int > quiet_to and quiet_to < t_end_s:
                t_ctl = controller.next_action_s(sim, quiet_to) if controller else math.inf
                if t_ctl == math.inf:
                    sim.advance_to(quiet_to)
                    return sim.finish("settled")
                sim.advance_to(max(t_ctl, sim.t_s))
                assert controller is not None  # a finite action time comes from one
                controller.act(sim)
                continue
        elif controller is None:
            sim.advance_to(min(sim.next_internal_event_s(t_end_s), t_end_s))
            continue
        else:
            t_int, exact = sim.next_event_or_bound_s(t_end_s)
            # The controller acts before a bound on the board's next event (a PWM edge of
            # the MCU, usually): no need to know that event; else know it better and ask
            # again (the controller goes on from where it stopped).
            while True:
                t_lim = t_int if t_int < t_end_s else t_end_s
                t_ctl = controller.next_action_s(sim, t_lim)
                if exact or t_ctl <= t_lim or t_int >= t_end_s:
                    break
                t_int, exact = sim.next_event_or_bound_s(t_end_s)
            if t_ctl <= t_lim:
                sim.advance_to(t_ctl if t_ctl > sim.t_s else sim.t_s)
                controller.act(sim)
            else:
                sim.advance_to(t_lim)
            continue
        t_ctl = controller.next_action_s(sim, min(t_int, t_end_s)) if controller else math.inf
        if t_ctl <= min(t_int, t_end_s):
            sim.advance_to(max(t_ctl, sim.t_s))
            assert controller is not None
            controller.act(sim)
        else:
            sim.advance_to(min(t_int, t_end_s))
    return sim.finish("event" if stopped() else "duration")
