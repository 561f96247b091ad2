"""The solver's view of one continuous state between events: its anchor (flow in force, start
time and value, armed guards) and the search for the next guard crossing over all anchors.

:class:`~reflexsim.engine.Simulator` keeps one :class:`Anchor` per state and replaces it at
every event that changes the state's mode; :func:`scan` finds the earliest crossing up to a
horizon, searching each anchor only as far as asked (a multi-state flow first through its
quiet bound, :meth:`Anchor.quiet_to`), and :meth:`Anchor.lazy_step` says how far a caller
may be told nothing happens without searching at all. Nothing here knows a part.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .hybrid import Guard
from .linear import AffineFlow

__all__ = ["Anchor", "same_flow", "scan", "QUIET_ULPS", "LAZY_GROWTH"]

#: Ulps of the time (s) a quiet bound is moved earlier on the global time axis, so that the
#: rounding of ``t0 + bound`` (half an ulp) cannot carry it onto its crossing.
QUIET_ULPS = 4.0
#: Growth of the lazily searched window of a multi-state flow, from its start
#: (:meth:`reflexsim.engine.Simulator.next_event_or_bound_s`): a flow left alone is searched
#: a logarithmic number of times.
LAZY_GROWTH = 10.0


class Anchor:
    """A state's flow in force since ``t0``, from ``x0``, with its armed guards.

    Parameters
    ----------
    t0 : float
        Start (s).
    x0 : ndarray, shape (n,)
        State at ``t0``.
    flow : Flow
        The flow in force.
    guards : list of (Guard, scope)
        The armed guards, each with the scope of the part whose transition it is.
    specs : list of (c, level, direction)
        The guards' thresholds, as :meth:`~reflexsim.linear.AffineFlow.first_crossing`
        takes them.
    epoch : int
        Counter of the trajectory law (see :meth:`reflexsim.hybrid.Scope.epoch`).
    """

    __slots__ = ("t0", "x0", "flow", "guards", "specs", "best_t", "best", "searched_to",
                 "epoch", "scalar", "quiet_to_s", "quiet_capped", "offered_to", "memo_t",
                 "memo_x")

    def __init__(self, t0: float, x0: np.ndarray, flow, guards: list[tuple[Guard, Any]],
                 specs: list, epoch: int) -> None:
        self.t0 = t0
        self.x0 = x0
        self.flow = flow
        self.guards = guards
        self.specs = specs
        #: Earliest crossing found so far (s) and its guard.
        self.best_t = math.inf
        self.best: tuple[Guard, Any] | None = None
        #: Searched up to this time (s).
        self.searched_to = -math.inf
        self.epoch = epoch
        #: An affine flow (single-time values and bounds in plain Python).
        self.scalar = isinstance(flow, AffineFlow)
        #: Before this time (s) no guard can be crossed (multi-state flows; None: not asked).
        self.quiet_to_s: float | None = None
        self.quiet_capped = False
        #: Up to this time (s) a caller was told no guard is crossed (lazy bounds).
        self.offered_to = -math.inf
        #: The last single-time value (s, list of floats).
        self.memo_t = math.nan
        self.memo_x: list[float] = []

    def quiet_to(self, horizon: float) -> float:
        """Time (s) before which the guards cannot be crossed (the start if the flow gives no
        bound); refined no further than ``horizon`` (s) needs."""
        q = self.quiet_to_s
        if q is None or (self.quiet_capped and q < horizon):
            bound = getattr(self.flow, "quiet_for", None)
            q = self.t0 + (bound(self.x0, self.specs, horizon - self.t0)
                           if bound is not None and self.specs else 0.0)
            if self.t0 < q < math.inf:
                # A tight bound (within ulps of the crossing, as a decelerating motor's) must
                # stay short of it once rounded onto the global time axis, where the search
                # past it restarts (from q - t0): a few ulps of q earlier.
                q = max(self.t0, q - QUIET_ULPS * math.ulp(q))
            self.quiet_to_s = q
            # Newton stopped once past the horizon: a further horizon may refine it.
            self.quiet_capped = q >= horizon and math.isfinite(q)
        return q

    def lazy_step(self, horizon: float, now: float) -> float | None:
        """How far (s) a caller may be told no guard of this anchor is crossed without a
        search: its quiet bound, then windows :data:`LAZY_GROWTH` times longer from its start
        each time that was offered; ``None`` if it needs no bound (a scalar or guard-less
        flow, one searched past ``horizon``), ``now`` if it has none (search it)."""
        if not self.scalar or self.flow.n == 1 or not self.specs or self.best_t <= horizon \
                or self.searched_to >= horizon:
            return None  # affine multi-state flows only: a scalar one is searched for ever
        q = self.quiet_to(horizon)
        offered = max(self.offered_to, now)  # the caller knows the board up to here
        if q > offered:
            return q
        if offered > self.t0:
            return self.t0 + LAZY_GROWTH * (offered - self.t0)
        return now


def same_flow(f, g) -> bool:
    """Whether two flows are the same trajectory law (shared affine flows are one object;
    equal matrices count too, whatever a flow cache does)."""
    if f is g:
        return True
    return (isinstance(f, AffineFlow) and isinstance(g, AffineFlow)
            and np.array_equal(f.a, g.a) and np.array_equal(f.b, g.b))


def scan(anchors: dict[str, Anchor], horizon: float, search_horizon_s: float
         ) -> tuple[float, str | None, tuple[Guard, Any] | None]:
    """The earliest guard crossing of ``anchors`` known once each is searched up to
    ``horizon`` (s): ``(time, state, (guard, scope))``, the time past ``horizon`` (or
    ``inf``) if none comes before it.

    Scalar flows are searched for ever at once, analytically. Others are searched ten times
    further ahead than asked each time (at most to ``search_horizon_s``), so that a flow
    re-anchored at every PWM edge searches a short window and one left alone extends its
    search a logarithmic number of times; none while its quiet bound covers ``horizon``.
    """
    best_t, best_name, best_g = math.inf, None, None
    for name, a in anchors.items():
        if a.best_t > horizon and a.searched_to < horizon:
            if a.flow.n == 1:
                until = math.inf
            elif horizon <= a.t0:
                continue  # just re-anchored: nothing to search yet (best_t is inf)
            elif horizon <= (quiet := a.quiet_to(horizon)):
                a.searched_to = quiet  # no guard can be crossed before it
                if a.best_t < best_t:
                    best_t, best_name, best_g = a.best_t, name, a.best
                continue
            else:
                ahead = max(horizon - a.t0, 0.0)
                until = max(horizon, min(search_horizon_s, a.t0 + 10.0 * ahead))
            if a.specs:
                tc, k = a.flow.first_crossing(a.x0, a.specs, max(a.searched_to - a.t0, 0.0),
                                              until - a.t0)
                if k >= 0 and a.t0 + tc < a.best_t:
                    a.best_t, a.best = a.t0 + tc, a.guards[k]
            a.searched_to = until
        if a.best_t < best_t:
            best_t, best_name, best_g = a.best_t, name, a.best
    return best_t, best_name, best_g
