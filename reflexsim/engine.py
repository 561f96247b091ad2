"""Generic hybrid event-driven solver of a :class:`~reflexsim.hybrid.Board`.

The solver knows parts, their states, flows, guards and ports, and a time-ordered queue;
it knows no thermistor or 555. Continuous states are advanced exactly between discrete
events (closed-form affine flows, :mod:`reflexsim.linear`, or a part's numeric window);
guard crossings are root-found on those trajectories, never sampled; scheduled calls
(response delays, propagation, PWM edges, the scenario's own events) wait in the queue. The
cost therefore grows with the number of events, not with simulated time.

A *controller* (the behavioural brain of :mod:`reflexsim.brain`, or the emulated ATmega328P
of :mod:`reflexsim.mcu`) drives the board's pins through :meth:`Simulator.set_pin` and
:meth:`Simulator.set_pin_pwm`, reads the ADC input with :meth:`Simulator.divider_v` (or
:meth:`Simulator.predict_divider_v` for instants up to the next internal event) and the
Q-sense input with :meth:`Simulator.q_level`. The board names those through its ``pins``
and ``sensors`` (``adc``, ``temp``, ``q_sense``, ``released``, ``gap``). The run loop that
lets the two take turns is :func:`reflexsim.driver.run` (re-exported here as :func:`run`,
with :class:`SimResult` and :class:`Controller`).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .anchors import LAZY_GROWTH, QUIET_ULPS, Anchor, same_flow, scan
from .driver import Controller, SimResult, StopReason, run
from .errors import SimulationError
from .events import Event, EventLog
from .hybrid import Board, Guard, Part, build_board
from .recorder import evaluate_segments
from .trace import Trace

__all__ = ["Simulator", "SimResult", "SimulationError", "Controller", "run",
           "SETTLE_TAUS", "StopReason", "MAX_EVENTS_PER_INSTANT", "LAZY_GROWTH",
           "QUIET_ULPS"]

#: Events allowed at one instant before the run is declared stuck (a Zeno loop).
MAX_EVENTS_PER_INSTANT = 10_000


#: A run is settled when nothing happens for this many of the slowest time constant in force:
#: every continuous state is then within e^-20 (2e-9) of its asymptote, so no threshold short
#: of that residue can still be crossed.
SETTLE_TAUS = 20.0


class _Scope:
    """One part's view of the simulation (:class:`reflexsim.hybrid.Scope`): its own state
    and port names, resolved to the board's states once."""

    __slots__ = ("_sim", "_part", "_names", "_fan")

    def __init__(self, sim: Simulator, part: Part, names: dict[str, str],
                 fan: dict[str, list[tuple[Part, str]]]) -> None:
        self._sim = sim
        self._part = part
        self._names = names
        self._fan = fan

    @property
    def t_s(self) -> float:
        return self._sim.t_s

    def value(self, name: str) -> np.ndarray:
        return self._sim.value(self._names[name])

    def flow(self, name: str):
        return self._sim._anchors[self._names[name]].flow

    def epoch(self, name: str) -> int:
        return self._sim._anchors[self._names[name]].epoch

    def reanchor(self, name: str, x: np.ndarray | None = None) -> None:
        self._sim.reanchor(self._names[name], x)

    def set(self, port: str, value: Any) -> None:
        io = self._part.io
        if port in io and io[port] == value:
            return
        io[port] = value
        for dst, dport in self._fan.get(port, ()):
            self._sim._deliver(dst, dport, value)

    def schedule(self, delay_s: float, then: Callable) -> int:
        return self._sim.schedule(self._sim.t_s + delay_s, lambda: then(self))

    def cancel(self, token: int | None) -> None:
        self._sim.cancel(token)

    def emit(self, kind: str, **data: Any) -> None:
        if kind not in self._part.emits:
            raise SimulationError(self._part.name, self._sim.t_s,
                                  f"emits {kind!r}, which it does not declare")
        self._sim.emit(kind, **data)


class Simulator:
    """Steppable simulation of a board.

    Parameters
    ----------
    system : Board or parameters
        The board to simulate, or parameters a board builder is registered for
        (:func:`reflexsim.hybrid.register_builder`; the paper's board is registered for
        :class:`~reflexsim.params.BoardParams` by :mod:`reflexsim.board`).
    record : bool
        Record a :class:`~reflexsim.trace.Trace` (off for batch runs that need only events).
    """

    def __init__(self, system, *, record: bool = True) -> None:
        board: Board = build_board(system)
        self.board = board
        self.p = board.params
        self.t_s = 0.0
        self.events = EventLog()
        self._queue: list[tuple[float, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self._cancelled: set[int] = set()
        self._pwm: dict[str, tuple[float, float, float, int]] = {}
        self._anchors: dict[str, Anchor] = {}
        self._record = record
        #: How far ahead crossing searches look (s); :func:`run` sets it to the end time.
        dur = getattr(getattr(self.p, "scenario", None), "duration_s", None)
        self.search_horizon_s = float(dur) if dur is not None else 1.0
        self._segments: list[tuple[float, float, dict[str, Anchor], tuple]] = []
        self._rec_last = 0.0
        #: Bumped whenever an anchor is replaced: the next-crossing scan's result is reused
        #: while it and the horizons it was made for hold.
        self._version = 0
        self._xcache: tuple | None = None
        #: Internal events processed so far: guard crossings and scheduled calls.
        self.n_crossings = 0
        self.n_scheduled = 0
        #: Per state, the guard tuples last armed and the list built from them.
        self._guard_memo: dict[str, tuple] = {}
        self._wire(board)
        for part in board.parts:
            for local, x0 in part.initial_state().items():
                g = self._global[(part.name, local)]
                self._anchors[g] = self._make_anchor(g, x0)
                self._version += 1
        for part in board.parts:
            part.start(self._scopes[part.name])

    def _wire(self, board: Board) -> None:
        """Resolve names once: each state's global name, owner and watchers, each output's
        fan-out, each part's scope."""
        count: dict[str, int] = {}
        for part in board.parts:
            for local in part.states:
                count[local] = count.get(local, 0) + 1
        self._global: dict[tuple[str, str], str] = {}
        #: global state -> (owning part, its local name, component names)
        self._owner: dict[str, tuple[Part, str]] = {}
        for part in board.parts:
            for local in part.states:
                g = local if count[local] == 1 else f"{part.name}.{local}"
                self._global[(part.name, local)] = g
                self._owner[g] = (part, local)
        #: global state -> continuous inputs that watch it (part, port), in part order
        self._watchers: dict[str, list[tuple[Part, str]]] = {g: [] for g in self._owner}
        fan: dict[str, dict[str, list[tuple[Part, str]]]] = {p.name: {} for p in board.parts}
        cont_src: dict[tuple[str, str], str] = {}
        for w in board.wires:
            if (w.src, w.src_port) in self._global:
                cont_src[(w.dst, w.dst_port)] = self._global[(w.src, w.src_port)]
            else:
                fan[w.src].setdefault(w.src_port, []).append(
                    (board.by_name[w.dst], w.dst_port))
        for part in board.parts:  # watchers in part order, whatever the wiring order
            for decl in part.ports:
                src = cont_src.get((part.name, decl.name))
                if src is not None:
                    self._watchers[src].append((part, decl.name))
        self._scopes: dict[str, _Scope] = {}
        for part in board.parts:
            names = {local: self._global[(part.name, local)] for local in part.states}
            for decl in part.ports:
                src = cont_src.get((part.name, decl.name))
                if src is not None:
                    names[decl.name] = src
            self._scopes[part.name] = _Scope(self, part, names, fan[part.name])
        #: global state -> parts whose flows may follow its trajectory (part, own state, port)
        self._followers: dict[str, list[tuple[Part, str, str]]] = {g: [] for g in self._owner}
        for (pname, pport), src in cont_src.items():
            part = board.by_name[pname]
            for local in part.states:
                self._followers[src].append((part, local, pport))
        #: (part name, discrete input) -> the transition its change causes
        self._handlers = {(part.name, port.name): port.on_change for part in board.parts
                          for port in part.ports if port.direction == "in"}
        self._pins = board.pins
        self._sensor = board.sensors
        #: Parts that record signals (their levels are noted per segment).
        self._level_parts = [p for p in board.parts if p.signals]

    # ------------------------------------------------------------------ part services
    def _make_anchor(self, g: str, x: np.ndarray, prev: Anchor | None = None) -> Anchor:
        part, local = self._owner[g]
        x = np.array(x, dtype=float)
        if not all(map(math.isfinite, x.tolist())):
            raise SimulationError(part.name, self.t_s,
                                  f"state {part.states[local]} became {x.tolist()}")
        scope = self._scopes[part.name]
        fl = part.flow(local, scope, x)
        own = part.guards(local)
        watched = [wpart.guards(port) for wpart, port in self._watchers[g]]
        memo = self._guard_memo.get(g)
        # Parts hand out the same guard tuples while their mode recurs (a PWM): the armed
        # list is then the one built last time (anchors only read it; a tuple cannot change).
        if memo is not None and memo[0] is own and type(own) is tuple and all(
                m is w and type(w) is tuple for m, w in zip(memo[1], watched, strict=True)):
            guards, specs = memo[2], memo[3]
        else:
            guards = [(gd, scope) for gd in own]
            for (wpart, _port), wg in zip(self._watchers[g], watched, strict=True):
                ws = self._scopes[wpart.name]
                guards.extend((gd, ws) for gd in wg)
            specs = [gd.spec for gd, _ in guards]
            self._guard_memo[g] = (own, watched, guards, specs)
        if prev is None:
            epoch = 0
        elif prev.flow is fl:
            epoch = prev.epoch
        elif self._followers[g]:  # someone follows this trajectory: compare the laws
            epoch = prev.epoch if same_flow(prev.flow, fl) else prev.epoch + 1
        else:
            epoch = prev.epoch + 1
        return Anchor(self.t_s, x, fl, guards, specs, epoch)

    def value(self, name: str, t_s: float | None = None) -> np.ndarray:
        """State ``name`` at ``t_s`` (default: now), valid until the next event."""
        a = self._anchors[name]
        t = self.t_s if t_s is None else t_s
        if t == a.t0:
            return a.x0
        if a.scalar:
            # Parts often read a state, then re-anchor it from the same instant: the
            # closed form is evaluated once (a fresh array each time: callers may write).
            if a.memo_t == t:
                return np.array(a.memo_x)
            a.memo_t, a.memo_x = t, a.flow.value_at(a.x0, t - a.t0)
            return np.array(a.memo_x)
        return a.flow.at(a.x0, [t - a.t0])[0]

    def value0(self, name: str, t_s: float | None = None) -> float:
        """First component of :meth:`value` (e.g. the bead temperature, °C), as a float, without
        the array."""
        a = self._anchors[name]
        t = self.t_s if t_s is None else t_s
        if t == a.t0:
            return float(a.x0[0])
        if a.scalar:
            if a.memo_t != t:
                a.memo_t, a.memo_x = t, a.flow.value_at(a.x0, t - a.t0)
            return float(a.memo_x[0])
        return float(a.flow.at(a.x0, [t - a.t0])[0][0])

    def anchor_flow(self, name: str):
        """The flow currently in force for state ``name``."""
        return self._anchors[name].flow

    def anchor_token(self, name: str) -> object:
        """An opaque object that stays the same (``is``) as long as state ``name`` is not
        re-anchored: while it does, the state's trajectory is the one it was."""
        return self._anchors[name]

    def reanchor(self, name: str, x: np.ndarray | None = None) -> None:
        """Restart state ``name``'s flow now from ``x`` (default: its current value) in the
        current modes; its guards are re-armed, and flows that follow its trajectory are
        restarted if its flow changed."""
        x = self.value(name) if x is None else x
        prev = self._anchors[name]
        new = self._make_anchor(name, x, prev)
        self._anchors[name] = new
        self._version += 1
        if new.epoch != prev.epoch:
            for part, local, port in self._followers[name]:
                if port in part.flow_inputs(local):
                    self.reanchor(self._global[(part.name, local)])

    def _deliver(self, part: Part, port: str, value: Any) -> None:
        """A discrete input of ``part`` changed to ``value``."""
        io = part.io
        if port in io and io[port] == value:
            return
        io[port] = value
        handler = self._handlers[(part.name, port)]
        if handler is not None:
            handler(self._scopes[part.name], value)

    def schedule(self, t_s: float, callback: Callable[[], None]) -> int:
        """Run ``callback`` at ``t_s``; returns a token for :meth:`cancel`."""
        if not t_s >= self.t_s:
            raise SimulationError("engine", self.t_s, f"event scheduled in the past ({t_s!r})")
        token = next(self._seq)
        heapq.heappush(self._queue, (t_s, token, callback))
        return token

    def cancel(self, token: int | None) -> None:
        """Cancel a scheduled callback (no-op for ``None``)."""
        if token is not None:
            self._cancelled.add(token)

    def emit(self, kind: str, source: str = "board", **data) -> Event:
        """Record an event at the current time."""
        return self.events.emit(self.t_s, source, kind, **data)

    # ------------------------------------------------------------------ controller API
    def set_pin(self, name: str, level: bool) -> None:
        """Drive pin ``name`` (the board's ``pins``: ``"cmd1"``, ``"cmd2"``, ``"reset_n"`` on
        the paper's board) to ``level`` now; stops a PWM on that pin."""
        if name not in self._pins:
            raise KeyError(f"unknown MCU pin {name!r}; pins: {', '.join(self._pins)}")
        if name in self._pwm:
            self.cancel(self._pwm.pop(name)[3])
        self._drive(name, bool(level))

    def set_pins(self, levels: Mapping[str, bool]) -> None:
        """Drive several pins at once (one instruction's write to a port): every level is
        in place before any part reacts, so no part sees an in-between combination (e.g.
        the bridge's inputs going 01 -> 10 pass no zero-length 11 brake)."""
        unknown = [name for name in levels if name not in self._pins]
        if unknown:  # before any pin changes
            raise KeyError(f"unknown MCU pin {unknown[0]!r}; pins: {', '.join(self._pins)}")
        changed = []
        for name, level in levels.items():
            if name in self._pwm:
                self.cancel(self._pwm.pop(name)[3])
            pname, port = self._pins[name]
            part = self.board.by_name[pname]
            if part.io.get(port) != bool(level):
                part.io[port] = bool(level)
                changed.append((part, port, bool(level)))
        for part, port, level in changed:
            handler = self._handlers[(part.name, port)]
            if handler is not None:
                handler(self._scopes[part.name], level)

    def _drive(self, name: str, level: bool) -> None:
        pname, port = self._pins[name]
        self._deliver(self.board.by_name[pname], port, level)

    def pin_level(self, name: str) -> bool:
        """Level pin ``name`` is driven at now."""
        pname, port = self._pins[name]
        return bool(self.board.by_name[pname].io[port])

    def set_pin_pwm(self, name: str, period_s: float, high_fraction: float,
                    origin_s: float = 0.0) -> None:
        """Drive pin ``name`` with a PWM: high from ``origin + k·period`` for
        ``high_fraction·period`` (edges exact). The pin takes the waveform's level now."""
        if not (period_s > 0 and 0.0 <= high_fraction <= 1.0):
            raise ValueError("PWM needs period_s > 0 and 0 <= high_fraction <= 1")
        if name not in self._pins:
            raise KeyError(f"unknown MCU pin {name!r}; pins: {', '.join(self._pins)}")
        if name in self._pwm:
            self.cancel(self._pwm.pop(name)[3])
        if high_fraction in (0.0, 1.0):
            self._drive(name, high_fraction == 1.0)
            return
        k = math.floor((self.t_s - origin_s) / period_s)
        high = self.t_s - origin_s - k * period_s < high_fraction * period_s
        self._pwm_edge(name, period_s, high_fraction, origin_s, k, high)

    def _pwm_edge(self, name: str, period: float, frac: float, origin: float, k: int,
                  high: bool) -> None:
        """Set the pin for period ``k``'s high (or low) phase and schedule the next edge;
        edge times come from integer period counts, so they never drift."""
        self._drive(name, high)
        if high:
            nxt, k_next = origin + (k + frac) * period, k
        else:
            nxt, k_next = origin + (k + 1) * period, k + 1
        token = self.schedule(max(nxt, self.t_s),
                              lambda: self._pwm_edge(name, period, frac, origin, k_next,
                                                     not high))
        self._pwm[name] = (period, frac, origin, token)

    def _sensor_map(self, name: str) -> tuple[str, Callable]:
        pname, port = self._sensor[name]
        part = self.board.by_name[pname]
        local, fn = part.maps[port]
        return self._global[(pname, local)], fn

    def _sensor_state(self, name: str) -> str:
        pname, port = self._sensor[name]
        return self._global[(pname, port)]

    def divider_v(self) -> float:
        """ADC input (V) now (the board's ``adc`` sensor)."""
        g, fn = self._sensor_map("adc")
        return float(fn(self.value(g)))

    def predict_divider_v(self, times_s) -> np.ndarray:
        """ADC input (V) at future instants, valid up to the next internal event."""
        g, fn = self._sensor_map("adc")
        a = self._anchors[g]
        return fn(a.flow.at(a.x0, np.asarray(times_s, dtype=float) - a.t0))

    def divider_v_at(self, t_s: float) -> float:
        """ADC input (V) at one instant up to the next internal event: one value of
        :meth:`predict_divider_v`, by the flow's single-time closed form."""
        g, fn = self._sensor_map("adc")
        a = self._anchors[g]
        x = a.flow.value_at(a.x0, t_s - a.t0) if a.scalar else a.flow.at(a.x0, [t_s - a.t0])[0]
        return float(fn(np.asarray(x)))

    def predict_temp_c(self, times_s) -> np.ndarray:
        """Bead temperature (°C) at future instants, valid up to the next internal event
        (the board's ``temp`` sensor)."""
        a = self._anchors[self._sensor_state("temp")]
        return a.flow.at(a.x0, np.asarray(times_s, dtype=float) - a.t0)[:, 0]

    def _level(self, name: str) -> bool:
        pname, port = self._sensor[name]
        return bool(self.board.by_name[pname].io[port])

    def q_level(self) -> bool:
        """Digital level the MCU's Q-sense input reads now (the ``q_sense`` sensor)."""
        return self._level("q_sense")

    def gap_m(self) -> float:
        """Finger gap (m) now (the ``gap`` sensor)."""
        g, fn = self._sensor_map("gap")
        return float(fn(self.value(g)))

    def release_level(self) -> bool:
        """Level of the gripper's release sensor now: high once the fingers have opened past
        the object width plus the release clearance (the ``released`` sensor)."""
        return self._level("released")

    # ------------------------------------------------------------------ time
    def _next_crossing(self, horizon: float
                       ) -> tuple[float, str | None, tuple[Guard, _Scope] | None]:
        c = self._xcache
        # Nothing re-anchored since a scan at least this far ahead: that scan's answer holds
        # (no flow needs searching again for a nearer horizon).
        if (c is not None and c[0] == self._version and c[1] >= horizon
                and c[2] == self.search_horizon_s):
            return c[3]
        result = scan(self._anchors, horizon, self.search_horizon_s)
        self._xcache = (self._version, horizon, self.search_horizon_s, result)
        return result

    def _next_scheduled(self) -> float:
        q = self._queue
        if not q:
            return math.inf
        if not self._cancelled:
            return q[0][0]
        while q and q[0][1] in self._cancelled:
            self._cancelled.discard(heapq.heappop(q)[1])
        return q[0][0] if q else math.inf

    def next_internal_event_s(self, horizon_s: float = math.inf) -> float:
        """Time (s) of the board's next own event, if it comes before ``horizon_s``."""
        t_sched = self._next_scheduled()
        h = min(t_sched, horizon_s)
        if not math.isfinite(h):
            h = max(self.search_horizon_s, self.t_s)
        t_cross, _, _ = self._next_crossing(h)
        return min(t_sched, t_cross)

    def next_event_or_bound_s(self, horizon_s: float = math.inf) -> tuple[float, bool]:
        """The board's next own event, or a time before which none can happen, whichever
        costs less to know.

        A multi-state flow re-anchored at every PWM edge of a controller would be searched
        far ahead at every edge (where its next crossing is, say, the release a second
        later) only to be re-anchored a millisecond on. Here such a flow is first bounded
        (:meth:`~reflexsim.linear.AffineFlow.quiet_for`, no search), then searched over
        windows growing :data:`LAZY_GROWTH` times from its start; the caller asks again
        (without advancing) when the bound came first.

        Returns
        -------
        (float, bool)
            ``(t, True)``: ``t`` is what :meth:`next_internal_event_s` returns for
            ``horizon_s``; ``(t, False)``: no internal event happens before ``t`` (s), which
            is earlier than that, and later than now.
        """
        t_sched = self._next_scheduled()
        h = t_sched if t_sched < horizon_s else horizon_s
        if h == math.inf:
            h = max(self.search_horizon_s, self.t_s)
        c = self._xcache
        if (c is not None and c[0] == self._version and c[1] >= h
                and c[2] == self.search_horizon_s):
            t = c[3][0]
            return (t_sched if t_sched < t else t), True
        now = self.t_s
        step = h
        lazy = []
        for a in self._anchors.values():
            cand = a.lazy_step(h, now)
            if cand is None:
                continue
            if cand <= now:  # nothing to bound it with: know the event
                return self.next_internal_event_s(horizon_s), True
            if cand < step:
                step = cand
            lazy.append(a)
        if step >= h:
            return min(t_sched, self._next_crossing(h)[0]), True
        t_cross = self._next_crossing(step)[0]
        if t_cross <= step:
            return min(t_sched, t_cross), True
        for a in lazy:
            a.offered_to = step
        return step, False

    def advance_to(self, t_target: float) -> None:
        """Process every internal event up to ``t_target`` (s) and stop there."""
        if t_target < self.t_s:
            raise SimulationError("engine", self.t_s, f"cannot go back to t = {t_target!r} s")
        same_instant = 0
        while True:
            t_sched = self._next_scheduled()
            t_cross, name, guard = self._next_crossing(t_sched if t_sched < t_target
                                                       else t_target)
            t_next = t_sched if t_sched <= t_cross else t_cross
            if t_next > t_target:
                break
            same_instant = same_instant + 1 if t_next == self.t_s else 0
            if same_instant > MAX_EVENTS_PER_INSTANT:
                raise SimulationError("engine", self.t_s, "events keep firing at one instant")
            if self._record:
                self._record_to(t_next)
            self.t_s = t_next
            if t_sched <= t_cross:
                _, token, cb = heapq.heappop(self._queue)
                self.n_scheduled += 1
                cb()
            else:
                assert name is not None and guard is not None  # a finite crossing has both
                self.n_crossings += 1
                self._fire(name, guard)
        if self._record:
            self._record_to(t_target)
        self.t_s = t_target

    def _fire(self, name: str, armed: tuple[Guard, _Scope]) -> None:
        a = self._anchors[name]
        guard, scope = armed
        then = guard.then
        # Snap the state onto the level where the functional names a single state component,
        # so that the discrete state and the continuous one agree exactly.
        x = self.value(name).copy()
        thr = guard.threshold
        nz = [i for i, ci in enumerate(thr.c) if ci != 0.0]
        if len(nz) == 1:
            x[nz[0]] = thr.level / thr.c[nz[0]]
        snapped = Anchor(self.t_s, x, a.flow, [], [], a.epoch)
        self._anchors[name] = snapped
        self._version += 1
        then(scope)
        if self._anchors[name] is snapped:
            self.reanchor(name, x)

    # ------------------------------------------------------------------ recording
    def _record_to(self, t: float) -> None:
        """Note the segment ``[last, t]`` with the anchors and discrete levels in force; it is
        evaluated in :meth:`finish`, one closed-form call per anchor."""
        if not self._record or (t <= self._rec_last and self._segments):
            return
        levels = tuple([p.levels() for p in self._level_parts])
        self._segments.append((self._rec_last, t, dict(self._anchors), levels))
        self._rec_last = t

    def finish(self, stopped_by: StopReason = "duration") -> SimResult:
        """The trace recorded so far and the event stream."""
        sig = self.board.trace_signals
        if self._record and self._segments:
            t, d = evaluate_segments(
                self._segments, self._owner, self._level_parts,
                {p.name: self._scopes[p.name]._names for p in self._level_parts},
                self.board.trace_signals, SimulationError)
        else:
            t, d = np.zeros(0), np.zeros((len(sig), 0))
        trace = Trace(t, tuple(n for n, _ in sig), tuple(u for _, u in sig), d)
        return SimResult(trace, self.events, self.p, stopped_by, self.t_s)

    # ------------------------------------------------------------------ settling
    def queue_empty(self) -> bool:
        """True when no callback (delay, propagation, PWM edge, scenario event) is pending."""
        return self._next_scheduled() == math.inf

    def settle_time_s(self) -> float:
        """:data:`SETTLE_TAUS` times the slowest time constant of the flows in force (s)."""
        return SETTLE_TAUS * max(a.flow.slowest_tau_s for a in self._anchors.values())
