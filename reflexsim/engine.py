"""Hybrid event-driven simulation of the reflex board.

Continuous states are advanced exactly between discrete events (closed-form affine flows,
:mod:`reflexsim.linear`); threshold crossings are root-found on those trajectories, never
sampled; scheduled events (response delays, bridge propagation, PWM edges, the scenario's
contact) are kept in a time-ordered queue. The cost therefore grows with the number of
events, not with simulated time.

A *controller* (the behavioural brain of :mod:`reflexsim.brain`, or the emulated ATmega328P
of :mod:`reflexsim.mcu`) drives the MCU pins through :meth:`Simulator.set_pin` and
:meth:`Simulator.set_pin_pwm`, reads the ADC input with :meth:`Simulator.divider_v` (or
:meth:`Simulator.predict_divider_v` for instants up to the next internal event) and the
Q-sense input with :meth:`Simulator.q_level`.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from .board import FLOWS, ReflexBoard, Threshold
from .errors import SimulationError
from .events import Event, EventLog
from .linear import AffineFlow
from .params import BoardParams
from .trace import Trace

__all__ = ["Simulator", "SimResult", "SimulationError", "Controller", "simulate", "run",
           "SIGNALS", "SETTLE_TAUS", "StopReason"]

#: Recorded signals and their units, in trace order.
SIGNALS: tuple[tuple[str, str], ...] = (
    ("temp_bead_c", "degC"),
    ("v_div", "V"),
    ("v_threshold", "V"),
    ("v_comp", "V"),
    ("v_cap", "V"),
    ("v_q", "V"),
    ("v_qbar", "V"),
    ("cmd1", "1"),
    ("cmd2", "1"),
    ("reset_n", "1"),
    ("in1", "1"),
    ("in2", "1"),
    ("v_motor", "V"),
    ("i_motor", "A"),
    ("omega_out", "rad/s"),
    ("gap_m", "m"),
)

#: Block that owns each flow (named in errors).
_BLOCK_OF_FLOW = {"temp": "thermal", "vcomp": "comparator", "vcap": "timer555",
                  "vq": "timer555", "vqbar": "fet_inverter", "motor": "motor"}

#: Where each recorded segment is sampled, as fractions of its length: geometric near the
#: start (fast edges right after an event) and uniform over the rest.
_SEGMENT_PATTERN = np.unique(np.concatenate(([0.0], np.geomspace(1e-4, 1.0, 8),
                                             np.linspace(0.0, 1.0, 6))))

#: Events allowed at one instant before the run is declared stuck (a Zeno loop).
MAX_EVENTS_PER_INSTANT = 10_000


class Controller(Protocol):
    """What drives the MCU pins of the board."""

    def start(self, sim: Simulator) -> None:
        """Called once at t = 0."""

    def next_action_s(self, sim: Simulator, t_limit_s: float) -> float:
        """Earliest time (s) the controller acts, given no internal event before ``t_limit_s``;
        ``inf`` for none. May look at the board's trajectory up to ``t_limit_s``."""

    def act(self, sim: Simulator) -> None:
        """Act at ``sim.t_s`` (the time last returned by :meth:`next_action_s`)."""


#: Why a run ended: a stop event was emitted, nothing could happen any more (``settled``), or
#: the end time was reached.
StopReason = Literal["event", "settled", "duration"]

#: A run is settled when nothing happens for this many of the slowest time constant in force:
#: every continuous state is then within e^-20 (2e-9) of its asymptote, so no threshold short
#: of that residue can still be crossed.
SETTLE_TAUS = 20.0


@dataclass(frozen=True)
class SimResult:
    """Outcome of a simulation: the recorded signals and the event stream.

    Attributes
    ----------
    trace : Trace
        Recorded signals (empty when not recorded).
    events : EventLog
        The event stream.
    params : BoardParams
        Parameters simulated.
    stopped_by : {"event", "settled", "duration"}
        Why the run ended (see :func:`run`).
    t_end_s : float
        Simulated time at which it ended (s).
    """

    trace: Trace
    events: EventLog
    params: BoardParams
    stopped_by: StopReason = "duration"
    t_end_s: float = math.nan


@dataclass
class _Anchor:
    t0: float
    x0: np.ndarray
    flow: object
    thresholds: list[Threshold]
    best_t: float = math.inf
    best: Threshold | None = None
    searched_to: float = -math.inf


class Simulator:
    """Steppable simulation of the reflex board.

    Parameters
    ----------
    p : BoardParams
        Parameters (``hbridge.override_enabled`` connects the reflex).
    record : bool
        Record a :class:`~reflexsim.trace.Trace` (off for batch runs that need only events).
    """

    def __init__(self, p: BoardParams, *, record: bool = True) -> None:
        self.p = p
        self.t_s = 0.0
        self.events = EventLog()
        self.board = ReflexBoard(p)
        self._queue: list[tuple[float, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self._cancelled: set[int] = set()
        self._pwm: dict[str, tuple[float, float, float, int]] = {}
        self._anchors: dict[str, _Anchor] = {}
        self._record = record
        #: How far ahead crossing searches look (s); :func:`run` sets it to the end time.
        self.search_horizon_s = p.scenario.duration_s
        self._segments: list[tuple[float, float, dict[str, _Anchor], tuple]] = []
        self._rec_last = 0.0
        for name, x0 in self.board.initial_state().items():
            self._anchors[name] = self._make_anchor(name, x0)
        self.board.bind(self)

    # ------------------------------------------------------------------ board services
    def _make_anchor(self, name: str, x: np.ndarray) -> _Anchor:
        if not np.all(np.isfinite(x)):
            raise SimulationError(_BLOCK_OF_FLOW[name], self.t_s,
                                  f"state {FLOWS[name]} became {x.tolist()}")
        x = np.array(x, dtype=float)
        return _Anchor(self.t_s, x, self.board.flow_for(name, x), self.board.thresholds_for(name))

    def value(self, name: str, t_s: float | None = None) -> np.ndarray:
        """State of flow ``name`` at ``t_s`` (default: now), valid until the next event."""
        a = self._anchors[name]
        t = self.t_s if t_s is None else t_s
        if t == a.t0:
            return a.x0
        if isinstance(a.flow, AffineFlow):
            return a.flow.at1(a.x0, t - a.t0)
        return a.flow.at(a.x0, [t - a.t0])[0]

    def anchor_flow(self, name: str):
        """The flow currently in force for ``name``."""
        return self._anchors[name].flow

    def reanchor(self, name: str, x: np.ndarray | None = None) -> None:
        """Restart flow ``name`` now from ``x`` (default: its current value) in the current
        discrete state; its thresholds are re-armed."""
        x = self.value(name) if x is None else x
        self._anchors[name] = self._make_anchor(name, x)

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
        """Drive MCU pin ``name`` (``"cmd1"``, ``"cmd2"``, ``"reset_n"``) to ``level`` now;
        stops a PWM on that pin."""
        if name not in self.board.pins:
            raise KeyError(f"unknown MCU pin {name!r}; pins: {', '.join(self.board.pins)}")
        if name in self._pwm:
            self.cancel(self._pwm.pop(name)[3])
        self.board.set_pin(name, bool(level))

    def set_pin_pwm(self, name: str, period_s: float, high_fraction: float,
                    origin_s: float = 0.0) -> None:
        """Drive pin ``name`` with a PWM: high from ``origin + k·period`` for
        ``high_fraction·period`` (edges exact). The pin takes the waveform's level now."""
        if not (period_s > 0 and 0.0 <= high_fraction <= 1.0):
            raise ValueError("PWM needs period_s > 0 and 0 <= high_fraction <= 1")
        if name in self._pwm:
            self.cancel(self._pwm.pop(name)[3])
        if high_fraction in (0.0, 1.0):
            self.board.set_pin(name, high_fraction == 1.0)
            return
        k = math.floor((self.t_s - origin_s) / period_s)
        high = self.t_s - origin_s - k * period_s < high_fraction * period_s
        self._pwm_edge(name, period_s, high_fraction, origin_s, k, high)

    def _pwm_edge(self, name: str, period: float, frac: float, origin: float, k: int,
                  high: bool) -> None:
        """Set the pin for period ``k``'s high (or low) phase and schedule the next edge;
        edge times come from integer period counts, so they never drift."""
        self.board.set_pin(name, high)
        if high:
            nxt, k_next = origin + (k + frac) * period, k
        else:
            nxt, k_next = origin + (k + 1) * period, k + 1
        token = self.schedule(max(nxt, self.t_s),
                              lambda: self._pwm_edge(name, period, frac, origin, k_next,
                                                     not high))
        self._pwm[name] = (period, frac, origin, token)

    def divider_v(self) -> float:
        """ADC input (V) now."""
        return float(self.board.divider_v(self.value("temp")[0]))

    def predict_divider_v(self, times_s) -> np.ndarray:
        """ADC input (V) at future instants, valid up to the next internal event."""
        return self.board.divider_v(self.predict_temp_c(times_s))

    def predict_temp_c(self, times_s) -> np.ndarray:
        """Bead temperature (°C) at future instants, valid up to the next internal event."""
        a = self._anchors["temp"]
        return a.flow.at(a.x0, np.asarray(times_s, dtype=float) - a.t0)[:, 0]

    def q_level(self) -> bool:
        """Digital level the MCU's Q-sense input reads now."""
        return self.board.q_sense

    def gap_m(self) -> float:
        """Finger gap (m) now."""
        return float(self.board.gap_m(self.value("motor")[2]))

    def release_level(self) -> bool:
        """Level of the gripper's release sensor now: high once the fingers have opened past
        the object width plus the release clearance."""
        return not self.board.object_present

    # ------------------------------------------------------------------ time
    def _next_crossing(self, horizon: float) -> tuple[float, str | None, Threshold | None]:
        best_t, best_name, best_thr = math.inf, None, None
        for name, a in self._anchors.items():
            if a.best_t > horizon and a.searched_to < horizon:
                # Scalar flows: for ever, analytically. Others: ten times further ahead than
                # asked each time (at most the end of the run), so a flow re-anchored at
                # every PWM edge searches a short window, and one left alone extends its
                # search a logarithmic number of times.
                if a.flow.n == 1:
                    until = math.inf
                else:
                    ahead = max(horizon - a.t0, 0.0)
                    until = max(horizon, min(self.search_horizon_s, a.t0 + 10.0 * ahead))
                tc, k = a.flow.first_crossing(
                    a.x0, [(t.c, t.level, t.direction) for t in a.thresholds],
                    max(a.searched_to - a.t0, 0.0), until - a.t0)
                if k >= 0 and a.t0 + tc < a.best_t:
                    a.best_t, a.best = a.t0 + tc, a.thresholds[k]
                a.searched_to = until
            if a.best_t < best_t:
                best_t, best_name, best_thr = a.best_t, name, a.best
        return best_t, best_name, best_thr

    def _next_scheduled(self) -> float:
        q = self._queue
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

    def advance_to(self, t_target: float) -> None:
        """Process every internal event up to ``t_target`` (s) and stop there."""
        if t_target < self.t_s:
            raise SimulationError("engine", self.t_s, f"cannot go back to t = {t_target!r} s")
        same_instant = 0
        while True:
            t_sched = self._next_scheduled()
            t_cross, name, thr = self._next_crossing(min(t_sched, t_target))
            t_next = min(t_sched, t_cross)
            if t_next > t_target:
                break
            same_instant = same_instant + 1 if t_next == self.t_s else 0
            if same_instant > MAX_EVENTS_PER_INSTANT:
                raise SimulationError("engine", self.t_s, "events keep firing at one instant")
            self._record_to(t_next)
            self.t_s = t_next
            if t_sched <= t_cross:
                _, token, cb = heapq.heappop(self._queue)
                cb()
            else:
                self._fire(name, thr)
        self._record_to(t_target)
        self.t_s = t_target

    def _fire(self, name: str, thr: Threshold) -> None:
        a = self._anchors[name]
        # Snap the state onto the level where the functional names a single state component,
        # so that the discrete state and the continuous one agree exactly.
        x = self.value(name).copy()
        nz = [i for i, ci in enumerate(thr.c) if ci != 0.0]
        if len(nz) == 1:
            x[nz[0]] = thr.level / thr.c[nz[0]]
        snapped = _Anchor(self.t_s, x, a.flow, [])
        self._anchors[name] = snapped
        self.board.on_threshold(thr, self.t_s)
        if self._anchors[name] is snapped:
            self.reanchor(name, x)

    # ------------------------------------------------------------------ recording
    def _record_to(self, t: float) -> None:
        """Note the segment ``[last, t]`` with the anchors and discrete levels in force; it is
        evaluated in :meth:`finish`, one closed-form call per anchor."""
        if not self._record or (t <= self._rec_last and self._segments):
            return
        b = self.board
        levels = (float(b.pins["cmd1"]), float(b.pins["cmd2"]), float(b.pins["reset_n"]),
                  float(b.in1), float(b.in2), b.v_release if b.comp_low else b.v_trip,
                  b.elec, b.v_src, b.r_series)
        self._segments.append((self._rec_last, t, dict(self._anchors), levels))
        self._rec_last = t

    def _evaluate_segments(self) -> tuple[np.ndarray, np.ndarray]:
        segs = self._segments
        lens = np.array([_SEGMENT_PATTERN.size if t1 > t0 else 1 for t0, t1, _, _ in segs])
        offs = np.concatenate(([0], np.cumsum(lens)))
        ts = np.concatenate([t0 + (t1 - t0) * _SEGMENT_PATTERN if t1 > t0 else np.array([t0])
                             for t0, t1, _, _ in segs])
        seg = np.repeat(np.arange(len(segs)), lens)
        vals = {comp: np.empty(ts.size) for comps in FLOWS.values() for comp in comps}
        for name, comps in FLOWS.items():
            groups: dict[int, list[int]] = {}
            anchors = {}
            for j, (_, _, anc, _) in enumerate(segs):
                a = anc[name]
                groups.setdefault(id(a), []).append(j)
                anchors[id(a)] = a
            for key, members in groups.items():
                a = anchors[key]
                idx = np.concatenate([np.arange(offs[j], offs[j + 1]) for j in members])
                x = a.flow.at(a.x0, ts[idx] - a.t0)
                if not np.all(np.isfinite(x)):
                    j = int(np.argwhere(~np.isfinite(x))[0][0])
                    raise SimulationError(_BLOCK_OF_FLOW[name], float(ts[idx][j]),
                                          f"state {comps} is not finite")
                for k, comp in enumerate(comps):
                    vals[comp][idx] = x[:, k]
        lv = [self._segments[j][3] for j in seg]
        cmd1, cmd2, reset_n, in1, in2, v_thr = (np.array([x[i] for x in lv]) for i in range(6))
        elec = np.array([x[6] for x in lv])
        v_src = np.array([x[7] for x in lv])
        r_ser = np.array([x[8] for x in lv])
        i_m, om = vals["i_motor"], vals["omega_motor"]
        v_motor = np.where(elec == "open", self.p.motor.k_v_s_per_rad * om, v_src - r_ser * i_m)
        temp = vals["temp_bead_c"]
        rows = {
            "temp_bead_c": temp, "v_div": self.board.divider_v(temp), "v_threshold": v_thr,
            "v_comp": vals["v_comp"], "v_cap": vals["v_cap"], "v_q": vals["v_q"],
            "v_qbar": vals["v_qbar"], "cmd1": cmd1, "cmd2": cmd2, "reset_n": reset_n,
            "in1": in1, "in2": in2, "v_motor": v_motor, "i_motor": i_m,
            "omega_out": om / self.p.motor.gear_ratio, "gap_m": self.board.gap_m(vals[
                "theta_motor"]),
        }
        return ts, np.vstack([rows[name] for name, _ in SIGNALS])

    def finish(self, stopped_by: StopReason = "duration") -> SimResult:
        """The trace recorded so far and the event stream."""
        if self._record and self._segments:
            t, d = self._evaluate_segments()
        else:
            t, d = np.zeros(0), np.zeros((len(SIGNALS), 0))
        trace = Trace(t, tuple(n for n, _ in SIGNALS), tuple(u for _, u in SIGNALS), d)
        return SimResult(trace, self.events, self.p, stopped_by, self.t_s)

    # ------------------------------------------------------------------ settling
    def queue_empty(self) -> bool:
        """True when no callback (delay, propagation, PWM edge, scenario event) is pending."""
        return self._next_scheduled() == math.inf

    def settle_time_s(self) -> float:
        """:data:`SETTLE_TAUS` times the slowest time constant of the flows in force (s)."""
        return SETTLE_TAUS * max(a.flow.slowest_tau_s for a in self._anchors.values())


def run(sim: Simulator, controller: Controller | None, t_end_s: float, *,
        stop_kinds: Collection[str] = (), settle: bool = False,
        start: bool = True) -> SimResult:
    """Run ``sim`` with ``controller`` until ``t_end_s`` (s), or earlier.

    Parameters
    ----------
    sim : Simulator
    controller : Controller or None
    t_end_s : float
        Latest end time (s).
    stop_kinds : collection of str
        Stop right after an event of one of these kinds (``stopped_by = "event"``).
    settle : bool
        Stop once nothing can happen any more (``stopped_by = "settled"``): no callback is
        pending, the controller has nothing to do, and no threshold is crossed for
        :meth:`Simulator.settle_time_s`.
    start : bool
        Call ``controller.start`` first (False to continue an earlier run).
    """
    sim.search_horizon_s = max(t_end_s, sim.search_horizon_s if not start else t_end_s)
    if controller is not None and start:
        controller.start(sim)
    stops = frozenset(stop_kinds)

    def stopped() -> bool:
        return any(sim.events.has(k) for k in stops)

    while sim.t_s < t_end_s:
        if stopped():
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
                controller.act(sim)
                continue
        else:
            t_int = sim.next_internal_event_s(t_end_s)
        t_ctl = controller.next_action_s(sim, min(t_int, t_end_s)) if controller else math.inf
        if t_ctl <= min(t_int, t_end_s):
            sim.advance_to(max(t_ctl, sim.t_s))
            controller.act(sim)
        else:
            sim.advance_to(min(t_int, t_end_s))
    return sim.finish("event" if stopped() else "duration")


def simulate(p: BoardParams | None = None, *, brain: bool = True, record: bool = True,
             until: Literal["settled", "duration"] = "settled") -> SimResult:
    """Simulate the board with the behavioural brain.

    Parameters
    ----------
    p : BoardParams, optional
        Parameters (defaults if omitted). ``p.hbridge.override_enabled`` connects the reflex.
    brain : bool
        Run the behavioural firmware brain; without it the MCU pins hold the grip (brake).
    record : bool
        Record the trace.
    until : {"settled", "duration"}
        ``"settled"``: stop once nothing can happen any more (see :func:`run`), at the latest
        at ``p.scenario.duration_s``; ``"duration"``: simulate the whole ``duration_s``.

    Returns
    -------
    SimResult
    """
    from .brain import BehaviouralBrain

    if until not in ("settled", "duration"):
        raise ValueError(f"until must be 'settled' or 'duration', not {until!r}")
    p = p or BoardParams()
    sim = Simulator(p, record=record)
    return run(sim, BehaviouralBrain(p) if brain else None, p.scenario.duration_s,
               settle=until == "settled")
