"""The vocabulary of hybrid parts: ports, modes, flows, guards, transitions, events.

A *part* (one per module in :mod:`reflexsim.blocks`) says everything about its own
behaviour:

- its **parameters** (its params dataclass, passed to its constructor);
- its **continuous states** (:attr:`Part.states`: name → component names) and their initial
  values (:meth:`Part.initial_state`);
- its **ports** (:attr:`Part.ports`): discrete ``level``/``value`` inputs and outputs, and
  ``continuous`` inputs, through which it reads another part's state (a guard on it, or a
  flow that follows its trajectory); every state is also a continuous output of the same
  name;
- its **flow** per discrete mode (:meth:`Part.flow`: an affine flow, or the numeric
  window of :class:`~reflexsim.nonlinear.WindowedFlow`);
- its **guards** (:meth:`Part.guards`: :class:`Guard`, a :class:`Threshold` on a linear
  functional of one of its states or of a continuous input, plus the transition the crossing
  causes);
- the transitions themselves: methods of the part taking its :class:`Scope`, through which
  it changes its mode (re-anchoring its flows), sets output ports, schedules delayed events
  and emits events.

A :class:`Board` composes parts by wiring output ports to input ports; a generic solver
(:class:`reflexsim.engine.Simulator`) runs any board. Neither the board nor the solver knows
what a part is; no part knows the solver (it only sees the :class:`Scope` protocol).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

__all__ = ["Threshold", "Guard", "Port", "Part", "Scope", "Flow", "Board", "LogicInput",
           "up", "down", "affine", "derived", "register_builder", "build_board", "PortKind"]

#: What a port carries: a logic level, any discrete value, or a continuous state.
PortKind = Literal["level", "value", "continuous"]


class Flow(Protocol):
    """What the solver needs of a continuous flow (:class:`~reflexsim.linear.AffineFlow`,
    :class:`~reflexsim.nonlinear.WindowedFlow`)."""

    n: int

    @property
    def slowest_tau_s(self) -> float:
        """Longest time constant in force (s)."""

    def at(self, x0, tau) -> np.ndarray:
        """States (shape (m, n)) at times ``tau`` (s) after starting from ``x0``."""

    def first_crossing(self, x0, thresholds: Sequence[tuple[Sequence[float], float, int]],
                       t_from: float, t_to: float) -> tuple[float, int]:
        """First crossing in ``(t_from, t_to]`` of any threshold; ``(inf, -1)`` if none."""


def affine(a, b):
    """The shared :class:`~reflexsim.linear.AffineFlow` of ``x' = A x + b`` (imported on
    first use, so that declaring parts costs no scipy import)."""
    from .linear import flow

    return flow(a, b)


def derived(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` from ``fn``'s cache (``fn`` a :func:`functools.lru_cache` of a pure
    function of its arguments: what a part derives from frozen parameters once per set), or
    computed afresh by the function it wraps when an argument cannot be hashed."""
    try:
        hash(args)
    except TypeError:
        return fn.__wrapped__(*args)  # type: ignore[attr-defined]
    return fn(*args)


@dataclass(frozen=True, slots=True)
class Threshold:
    """A level on a linear functional of one state, crossed in one direction.

    Parameters
    ----------
    name : str
        What the crossing means, e.g. ``"comparator.trip"`` (for people and errors; nothing
        dispatches on it).
    flow : str
        The state it watches, as its part names it: one of the part's own states or one of
        its continuous input ports.
    c : tuple of float
        Coefficients of the functional ``c·x``.
    level : float
        Level in the functional's unit.
    direction : {1, -1}
        Upward or downward crossing.
    """

    name: str
    flow: str
    c: tuple[float, ...]
    level: float
    direction: int


@dataclass(frozen=True, slots=True, eq=False)
class Guard:
    """A :class:`Threshold` and the transition its crossing causes.

    Parameters
    ----------
    threshold : Threshold
    then : callable
        ``then(scope)``: the owning part's transition (changes its mode, sets outputs,
        schedules, emits).
    """

    threshold: Threshold
    then: Callable[[Scope], None]
    spec: tuple[tuple[float, ...], float, int] = field(init=False)

    def __post_init__(self) -> None:
        t = self.threshold
        object.__setattr__(self, "spec", (t.c, float(t.level), int(t.direction)))


def up(name: str, on: str, level: float, then: Callable[[Scope], None],
       c: tuple[float, ...] = (1.0,)) -> Guard:
    """A guard crossed upwards through ``level`` by ``c·x`` of ``on``."""
    return Guard(Threshold(name, on, c, level, 1), then)


def down(name: str, on: str, level: float, then: Callable[[Scope], None],
         c: tuple[float, ...] = (1.0,)) -> Guard:
    """A guard crossed downwards through ``level`` by ``c·x`` of ``on``."""
    return Guard(Threshold(name, on, c, level, -1), then)


@dataclass(frozen=True, slots=True)
class Port:
    """A declared input or output of a part.

    Parameters
    ----------
    name : str
        Port name, unique within the part.
    kind : {"level", "value", "continuous"}
        Logic level, any discrete value, or continuous. A part's states are its continuous
        outputs without being declared; a declared continuous output is a static map of one
        of them (:attr:`Part.maps`), read by a controller as a sensor.
    direction : {"in", "out"}
    on_change : callable, optional
        For discrete inputs: ``on_change(scope, value)``, the transition a change causes.
    unit : str
        Unit of the value.
    """

    name: str
    kind: PortKind
    direction: Literal["in", "out"]
    on_change: Callable[[Scope, Any], None] | None = None
    unit: str = "1"


class Scope(Protocol):
    """A part's view of the running simulation (implemented by the solver).

    Names are the part's own: its states and its ports.
    """

    @property
    def t_s(self) -> float:
        """Simulated time now (s)."""

    def value(self, name: str) -> np.ndarray:
        """Current value of one of the part's states or continuous inputs."""

    def flow(self, name: str) -> Flow:
        """The flow in force for one of the part's states or continuous inputs."""

    def epoch(self, name: str) -> int:
        """Counter that changes whenever the flow in force for ``name`` changes (the
        trajectory a downstream flow follows)."""

    def reanchor(self, name: str, x: np.ndarray | None = None) -> None:
        """Restart ``name``'s flow now (from ``x``, default its current value) in the
        current modes; its guards are re-armed. For a continuous input: its source state."""

    def set(self, port: str, value: Any) -> None:
        """Set a discrete output port (connected inputs see the change at once)."""

    def schedule(self, delay_s: float, then: Callable[[Scope], None]) -> int:
        """Call ``then(scope)`` ``delay_s`` (s) from now; returns a token for :meth:`cancel`."""

    def cancel(self, token: int | None) -> None:
        """Cancel a scheduled call (no-op for ``None``)."""

    def emit(self, kind: str, **data: Any) -> None:
        """Record an event now."""


class Part:
    """Base of a hybrid part: override what applies.

    Parameters
    ----------
    name : str
        Instance name on the board (names the part in errors).
    """

    #: Own continuous states: name → component names (filled by subclasses).
    states: Mapping[str, tuple[str, ...]] = {}
    #: Recorded signals and their units (filled by subclasses).
    signals: tuple[tuple[str, str], ...] = ()
    #: Event kinds the part emits (the solver refuses any other).
    emits: tuple[str, ...] = ()
    #: Static continuous outputs: port name → (own state, ``f(x)`` of its value, shape
    #: (..., n) → (...)), e.g. a divider voltage as a function of the bead temperature.
    maps: Mapping[str, tuple[str, Callable[[np.ndarray], Any]]] = {}

    def __init__(self, name: str) -> None:
        self.name = name
        #: Declared ports (set by subclasses).
        self.ports: tuple[Port, ...] = ()
        #: Current values of discrete ports (inputs as seen, outputs as set).
        self.io: dict[str, Any] = {}

    def initial_state(self) -> dict[str, np.ndarray]:
        """Initial value of every own state."""
        return {}

    def flow(self, state: str, s: Scope, x: np.ndarray) -> Flow:
        """The flow of ``state`` in the current mode, starting now from ``x``."""
        raise KeyError(state)

    def flow_inputs(self, state: str) -> tuple[str, ...]:
        """Continuous inputs whose trajectory the current flow of ``state`` follows (it is
        re-anchored whenever theirs changes)."""
        return ()

    def guards(self, on: str) -> Sequence[Guard]:
        """Guards armed now on ``on`` (an own state or a continuous input)."""
        return ()

    def start(self, s: Scope) -> None:
        """Events at t = 0 (schedule the scenario's own events, a power-up trip)."""

    def levels(self) -> tuple:
        """Discrete values the recorded signals need, at the current instant."""
        return ()

    def record(self, value: Callable[[str], np.ndarray],
               levels: Sequence[np.ndarray]) -> dict[str, np.ndarray]:
        """Recorded signals from the sampled states (``value(name)``, shape (m, n)) and the
        discrete values of :meth:`levels` at each sample (one array per entry)."""
        return {}

    def port(self, name: str) -> Port:
        """The declared port ``name``."""
        for p in self.ports:
            if p.name == name:
                return p
        raise KeyError(f"part {self.name!r} has no port {name!r}")


class LogicInput(Part):
    """A logic input with hysteresis (a Schmitt trigger) reading a continuous node.

    Parameters
    ----------
    name : str
    rise_v, fall_v : float
        Input levels (V) at which the output goes high and low.
    high : bool
        Initial output level.

    Ports: ``in`` (continuous), ``out`` (level).
    """

    def __init__(self, name: str, rise_v: float, fall_v: float, high: bool = False) -> None:
        super().__init__(name)
        self.ports = (Port("in", "continuous", "in", unit="V"), Port("out", "level", "out"))
        self.io["out"] = high
        self._high = high
        self._rise = (up(f"{name}.high", "in", rise_v, self._went_high),)
        self._fall = (down(f"{name}.low", "in", fall_v, self._went_low),)

    @property
    def high(self) -> bool:
        """Output level now."""
        return self._high

    def guards(self, on: str) -> Sequence[Guard]:
        """The one level the input can cross next."""
        return self._fall if self._high else self._rise

    def _went_high(self, s: Scope) -> None:
        self._switch(s, True)

    def _went_low(self, s: Scope) -> None:
        self._switch(s, False)

    def _switch(self, s: Scope, level: bool) -> None:
        self._high = level
        s.reanchor("in")  # re-arm on the other level before the output acts
        s.set("out", level)


@dataclass(frozen=True, slots=True)
class _Wire:
    src: str
    src_port: str
    dst: str
    dst_port: str


class Board:
    """A composition of parts wired by their ports.

    Parameters
    ----------
    parts : sequence of Part
        The parts, in the order the solver visits them (earlier states win ties between
        simultaneous crossings).
    wires : sequence of (str, str)
        ``("source_part.port", "dest_part.port")``: a discrete output to a discrete input, or
        a state (continuous output) to a continuous input.
    pins : mapping of str to str
        Inputs a controller drives (the MCU's outputs): pin name → ``"part.port"``.
    sensors : mapping of str to str
        Signals a controller reads: name → ``"part.port"`` (a discrete output or a state).
    trace : sequence of str, optional
        Order of the recorded signals (default: the parts' order).
    params : object, optional
        The parameters the board was built from (reported with the results).
    """

    def __init__(self, parts: Sequence[Part], wires: Sequence[tuple[str, str]], *,
                 pins: Mapping[str, str] | None = None,
                 sensors: Mapping[str, str] | None = None,
                 trace: Sequence[str] | None = None, params: Any = None) -> None:
        self.parts = tuple(parts)
        self.params = params
        self.by_name: dict[str, Part] = {}
        for p in self.parts:
            if p.name in self.by_name:
                raise ValueError(f"two parts are named {p.name!r}")
            self.by_name[p.name] = p
        self.wires = tuple(self._wire(a, b) for a, b in wires)
        driven = [(w.dst, w.dst_port) for w in self.wires]
        if len(set(driven)) != len(driven):
            raise ValueError("an input is driven by two outputs")
        self.pins = {k: self._endpoint(v, want="in") for k, v in (pins or {}).items()}
        self.sensors = {k: self._endpoint(v, want="out") for k, v in (sensors or {}).items()}
        for w in self.wires:  # inputs start at their sources' initial values
            src = self.by_name[w.src]
            if w.src_port in src.io:
                self.by_name[w.dst].io[w.dst_port] = src.io[w.src_port]
        sig = [s for p in self.parts for s in p.signals]
        units = dict(sig)
        if len(units) != len(sig):
            raise ValueError("two parts record a signal of the same name")
        order = list(trace) if trace is not None else [n for n, _ in sig]
        missing = [n for n in order if n not in units]
        if missing:
            raise ValueError(f"no part records {', '.join(missing)}")
        self.trace_signals: tuple[tuple[str, str], ...] = tuple((n, units[n]) for n in order)

    def _endpoint(self, ref: str, want: str) -> tuple[str, str]:
        part, _, port = ref.partition(".")
        if part not in self.by_name:
            raise ValueError(f"no part named {part!r} (in {ref!r})")
        p = self.by_name[part]
        if port in p.states and want == "out":
            return part, port
        d = p.port(port)
        if d.direction != want:
            raise ValueError(f"{ref!r} is an {d.direction}put, not an {want}put")
        return part, port

    def _wire(self, a: str, b: str) -> _Wire:
        src, sport = self._endpoint(a, want="out")
        dst, dport = self._endpoint(b, want="in")
        s_kind = ("continuous" if sport in self.by_name[src].states
                  else self.by_name[src].port(sport).kind)
        d_kind = self.by_name[dst].port(dport).kind
        if s_kind == "continuous" and sport not in self.by_name[src].states:
            raise ValueError(f"cannot wire {a!r}: a static map is read by a controller, wire "
                             "its state instead")
        if (s_kind == "continuous") != (d_kind == "continuous"):
            raise ValueError(f"cannot wire {a!r} ({s_kind}) to {b!r} ({d_kind})")
        return _Wire(src, sport, dst, dport)

    def part(self, name: str) -> Part:
        """The part named ``name``."""
        return self.by_name[name]

    @property
    def emits(self) -> frozenset[str]:
        """Every event kind the board's parts declare."""
        return frozenset(k for p in self.parts for k in p.emits)


#: Builders of a board from a parameter object, by the parameters' type (see
#: :func:`register_builder`).
_BUILDERS: dict[type, Callable[[Any], Board]] = {}


def register_builder(params_type: type, builder: Callable[[Any], Board]) -> None:
    """Declare how a board is built from parameters of ``params_type``, so that a solver
    given only parameters can build it (the paper's board registers itself for
    :class:`~reflexsim.params.BoardParams`)."""
    _BUILDERS[params_type] = builder


def build_board(system: Board | Any) -> Board:
    """``system`` itself if it is a :class:`Board`, else the board registered for its type."""
    if isinstance(system, Board):
        return system
    builder = _BUILDERS.get(type(system))
    if builder is None:
        raise TypeError(f"no board is registered for {type(system).__name__}: pass a Board "
                        "(e.g. reflexsim.board.paper_board(p))")
    return builder(system)
