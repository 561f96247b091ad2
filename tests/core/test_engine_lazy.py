"""The engine's lazy limits (:meth:`Simulator.next_event_or_bound_s`) against the exact next
event: a controller driving the bridge pins with random edges (every bridge state: forward,
reverse, coast with its free-wheel current, brake) gets the same events through
:func:`reflexsim.engine.run` as through the straightforward loop that always asks for the
board's exact next event, and is never told a limit past a board event."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.board import paper_board
from reflexsim.engine import Simulator, run
from reflexsim.linear import AffineFlow

from .conftest import with_section

#: Event times of the two paths agree to this (s), the race's own slack (a nanosecond on a
#: second): each crossing is refined to 1e-15 s + 4 ε t from brackets that depend on the
#: search windows, but where the functional crosses its level slowly (fingers coasting onto
#: a stop) its rounding (~1e-16 of its scale) over its slope makes the time uncertain by
#: picoseconds, and that error carries into the states the crossing snaps.
TIME_TOL_S = 1e-9
#: Event data (gaps, temperatures) agree to this, relative: the same closed forms at times
#: equal to TIME_TOL_S.
DATA_RTOL = 1e-9


class _Edges:
    """A controller setting ``(cmd1, cmd2)`` at given times; notes every limit it is given
    with the time it was asked at."""

    def __init__(self, edges: list[tuple[float, bool, bool]]) -> None:
        self.edges, self.i = edges, 0
        self.asked: list[tuple[float, float]] = []
        #: In call order: ("ask", now, limit) and ("act", now).
        self.calls: list[tuple] = []

    def start(self, sim) -> None:
        """Hold the grip (brake)."""
        sim.set_pin("cmd1", True)
        sim.set_pin("cmd2", True)

    def next_action_s(self, sim, t_limit_s: float) -> float:
        """The next edge."""
        self.asked.append((sim.t_s, t_limit_s))
        self.calls.append(("ask", sim.t_s, t_limit_s))
        return self.edges[self.i][0] if self.i < len(self.edges) else math.inf

    def act(self, sim) -> None:
        """Apply the edges due now."""
        self.calls.append(("act", sim.t_s))
        while self.i < len(self.edges) and self.edges[self.i][0] <= sim.t_s:
            _, c1, c2 = self.edges[self.i]
            sim.set_pin("cmd1", c1)
            sim.set_pin("cmd2", c2)
            self.i += 1


def _exact_run(sim: Simulator, ctl: _Edges, t_end: float) -> None:
    """The straightforward loop: the controller is always told the exact next event."""
    ctl.start(sim)
    sim.search_horizon_s = t_end
    while sim.t_s < t_end:
        t_int = sim.next_internal_event_s(t_end)
        lim = min(t_int, t_end)
        t_ctl = ctl.next_action_s(sim, lim)
        if t_ctl <= lim:
            sim.advance_to(max(t_ctl, sim.t_s))
            ctl.act(sim)
        else:
            sim.advance_to(lim)


def _noting_events(sim: Simulator) -> list[float]:
    """Times of every internal event ``sim`` processes (crossings and scheduled calls)."""
    times: list[float] = []
    fire, schedule = sim._fire, sim.schedule

    def fire_noted(name, armed):
        times.append(sim.t_s)
        fire(name, armed)

    def schedule_noted(t_s, callback):
        def noted():
            times.append(sim.t_s)
            callback()
        return schedule(t_s, noted)

    sim._fire = fire_noted  # type: ignore[method-assign]
    sim.schedule = schedule_noted  # type: ignore[method-assign]
    return times


_STATES = [(True, False), (False, True), (False, False), (True, True)]  # fwd, rev, coast, brake


@st.composite
def _edge_plans(draw):
    """Bursts of PWM-like edges: a start, a period (0.2–5 ms), a duty, two bridge states
    alternated, a number of periods; several bursts one after another."""
    t = draw(st.floats(0.0, 0.6))
    edges: list[tuple[float, bool, bool]] = []
    for _ in range(draw(st.integers(1, 2))):
        period = draw(st.floats(2e-4, 5e-3))
        duty = draw(st.floats(0.05, 0.95))
        on, off = draw(st.sampled_from(_STATES)), draw(st.sampled_from(_STATES))
        for _ in range(draw(st.integers(1, 25))):
            edges.append((t, *on))
            edges.append((t + duty * period, *off))
            t += period
        t += draw(st.floats(0.0, 0.05))
    return edges


@given(_edge_plans(), st.booleans(), st.floats(30.0, 90.0))
@settings(max_examples=20, deadline=None, derandomize=True)
def test_lazy_limits_give_the_exact_loops_events(board, edges, reflex, object_temp):
    p = with_section(board, "hbridge", override_enabled=reflex)
    p = with_section(p, "scenario", object_temp_c=object_temp)
    t_end = edges[-1][0] + 0.05
    lazy_sim, lazy = Simulator(paper_board(p), record=False), _Edges(edges)
    internal = _noting_events(lazy_sim)
    run(lazy_sim, lazy, t_end)
    exact_sim, exact = Simulator(paper_board(p), record=False), _Edges(edges)
    _exact_run(exact_sim, exact, t_end)
    a, b = list(lazy_sim.events), list(exact_sim.events)
    assert [(e.source, e.kind) for e in a] == [(e.source, e.kind) for e in b]
    for e, f in zip(a, b, strict=True):
        assert abs(e.t_s - f.t_s) <= TIME_TOL_S, (e, f)
        assert e.data.keys() == f.data.keys()
        for k, v in e.data.items():
            w = f.data[k]
            if isinstance(v, float):
                assert math.isclose(v, w, rel_tol=DATA_RTOL, abs_tol=1e-15), (k, v, w)
            else:
                assert v == w
    assert lazy_sim.n_crossings == exact_sim.n_crossings
    assert lazy_sim.n_scheduled == exact_sim.n_scheduled
    # No limit the lazy loop gave passes an event the board then processed before the
    # controller next acted (an act changes the board: what it causes comes after).
    for i, call in enumerate(lazy.calls):
        if call[0] == "ask":
            _, t_now, limit = call
            t_act = next((c[1] for c in lazy.calls[i:] if c[0] == "act"), math.inf)
            end = min(limit, t_act)
            assert not any(t_now < t < end for t in internal), (t_now, limit, t_act)


def test_the_motor_is_not_searched_at_every_pwm_edge(board, monkeypatch):
    """Under a 1 kHz PWM the motor's flow is re-anchored at every edge and its next crossing
    (the release, tens of ms on) lies far beyond the next edge: the controller is told a
    bound instead, and the motor's guards are searched only where an edge does not come
    first (each search of the straightforward loop costs a root refinement)."""
    p = with_section(board, "hbridge", override_enabled=False)
    period = 1e-3
    edges = []
    for k in range(200):
        edges += [(0.3 + k * period, True, False), (0.3 + (k + 0.6) * period, True, True)]
    searches = {"n": 0}
    original = AffineFlow.first_crossing

    def counted(self, *args):
        searches["n"] += self.n > 1
        return original(self, *args)

    monkeypatch.setattr(AffineFlow, "first_crossing", counted)
    sim, ctl = Simulator(paper_board(p), record=False), _Edges(edges)
    run(sim, ctl, edges[-1][0] + 0.01)
    lazy_searches = searches["n"]
    searches["n"] = 0
    _exact_run(Simulator(paper_board(p), record=False), _Edges(edges), edges[-1][0] + 0.01)
    # The straightforward loop searches at most forward edges (where the release lies
    # ahead; braking, the motor's speed is bounded away from zero for ever).
    assert searches["n"] >= 0.3 * len(edges)
    assert lazy_searches <= 0.1 * searches["n"]  # ten times fewer at least
    # The controller is asked at most twice per edge (at it, and at the bridge's response
    # 1 µs on) and a few times more where a bound was refined.
    assert len(ctl.asked) <= 2 * len(edges) + 20


def test_a_tight_bound_rounded_onto_the_time_axis_does_not_skip_its_crossing(board):
    """Regression (found by the property test above): the fingers stuck, the bridge coasts
    with 0.2 µA still in the winding; the free-wheel current reaches zero 6 ps later, and
    the quiet bound of that exactly known decay is within ulps of it. Rounded onto the time
    axis it must not pass the crossing, or the search restarted there misses it."""
    p = with_section(board, "hbridge", override_enabled=False)
    p = with_section(p, "scenario", object_temp_c=30.0)
    fwd, coast, brake = (True, False), (False, False), (True, True)
    t, edges = 0.03813507472738286, [(0.0, False, True), (0.0024659748636914293, *fwd)]
    for _ in range(9):
        edges += [(t, *coast), (t + 2.1362304687500002e-04, *brake)]
        t += 3.90625e-03
    t_end = edges[-1][0] + 0.05
    lazy_sim, exact_sim = (Simulator(paper_board(p), record=False) for _ in range(2))
    run(lazy_sim, _Edges(edges), t_end)
    _exact_run(exact_sim, _Edges(edges), t_end)
    assert lazy_sim.n_crossings == exact_sim.n_crossings
    assert [e.kind for e in lazy_sim.events] == [e.kind for e in exact_sim.events]


@given(st.floats(0.0, 1.2), st.lists(st.floats(0.0, 1.0), min_size=1, max_size=5))
@settings(max_examples=30, deadline=None, derandomize=True)
def test_value0_is_the_first_component_of_value(board, t_stop, fractions):
    """The float accessor the co-simulation reads the bead with gives exactly what the
    array one does, for every state, now and at instants up to the next event, asked in
    any order (it memoises the last instant)."""
    sim = Simulator(paper_board(board), record=False)
    sim.advance_to(t_stop)
    t_next = min(sim.next_internal_event_s(t_stop + 0.1), t_stop + 0.1)
    for name in sim._anchors:
        for f in [0.0, *fractions, *fractions[::-1]]:
            t = sim.t_s + f * (t_next - sim.t_s)
            assert sim.value0(name, t) == float(sim.value(name, t)[0])
        assert sim.value0(name) == float(sim.value(name)[0])
