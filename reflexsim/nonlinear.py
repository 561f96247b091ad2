"""A scalar flow that is nonlinear for a while, then affine: the FET inverter's turn-on.

While the 2N7000 turns on, its drain current depends nonlinearly on the drain voltage and on
a gate voltage that is still rising, so the drain has no closed form. :class:`WindowedFlow`
integrates it numerically (:mod:`reflexsim.rosenbrock`: a stiff Rodas3 integrator in plain
Python with a dense output, tight tolerances) over a short window and continues with an exact
:class:`~reflexsim.linear.AffineFlow` afterwards. It offers the same ``at`` and
``first_crossing`` as an affine flow, so the engine treats both alike.

The integration is the expensive part of a cold reflex run, so it is done once per
trajectory: a module-level cache (:data:`CACHE_SIZE` entries) keyed by the right-hand side's
identity (an explicit ``key``, or the function's code and immutable closure values), the
start value and the window serves the same turn-on again, e.g. in the second run of a race.
Nothing here imports scipy (its import alone would cost the race's start-up a third of a
second).
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence

import numpy as np

from . import rosenbrock
from .linear import AffineFlow, illinois

__all__ = ["WindowedFlow", "clear_cache", "cache_stats", "rodas_integrate", "set_integrator",
           "Integrator"]

#: Relative and absolute (V) tolerances of the window's integration (per step, on the
#: embedded error estimate and on the dense output's midpoint defect). Measured on the board's
#: turn-on against a 1e-12 run (tests/core/test_nonlinear.py and test_rosenbrock.py check the
#: bounds below over the FET's parameter range): the drain within 5e-4 V of it (1.2e-5 V at
#: the defaults, on a 5 V swing; scipy's LSODA at these tolerances, used before: 6.5e-5 V), so
#: its threshold crossings within 5e-4 V over the slope there (1.4e-14 s at the defaults).
RTOL, ATOL_V = 1e-5, 1e-5
#: A windowed flow serves a start value within this (relative, at least 1 V absolute scale)
#: of the one it was integrated from: far below the integrator's own tolerance (RTOL).
START_RTOL = 1e-9
#: A re-anchor inside the window (:meth:`WindowedFlow.shifted`) continues the same solution
#: from a start this close (V) to the solution's own value: the integrator's own absolute
#: tolerance. The gap comes from the time's resolution: one ulp of the simulated time (1.1e-16
#: s at 0.7 s, 3.6e-15 s at 20 s) moves the falling drain (up to ~1e9 V/s) by 1e-7 to 4e-6 V;
#: the engine snaps onto the level there.
SHIFT_ATOL_V = ATOL_V
#: Integrated turn-ons kept (least recently used dropped first).
CACHE_SIZE = 64

_CACHE: OrderedDict[Hashable, tuple] = OrderedDict()
_STATS = {"hits": 0, "misses": 0}
_LOCK = threading.Lock()  # the cache is shared by threads (e.g. a thread-pool sweep)


def clear_cache() -> None:
    """Forget every integrated window (benchmarks time cold runs with it)."""
    with _LOCK:
        _CACHE.clear()
        _STATS.update(hits=0, misses=0)


def cache_stats() -> dict[str, int]:
    """Hits and misses of the integration cache since the last :func:`clear_cache`."""
    return dict(_STATS, size=len(_CACHE))


def _immutable(x) -> bool:
    if x is None or isinstance(x, (bool, int, float, complex, str, bytes)):
        return True
    if isinstance(x, tuple):
        return all(_immutable(y) for y in x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        params = getattr(type(x), "__dataclass_params__", None)
        return bool(params and params.frozen) and all(
            _immutable(getattr(x, f.name)) for f in dataclasses.fields(x))
    return False


def _rhs_key(rhs: Callable) -> Hashable | None:
    """Identity of ``rhs`` by value: its code and closure, if every closed-over value is
    immutable (numbers, strings, tuples, frozen dataclasses); else ``None`` (not cached)."""
    code = getattr(rhs, "__code__", None)
    if code is None or getattr(rhs, "__defaults__", None) or getattr(rhs, "__kwdefaults__",
                                                                      None):
        return None
    cells = rhs.__closure__ or ()
    try:
        vals = tuple(c.cell_contents for c in cells)
    except ValueError:  # an empty cell
        return None
    if not _immutable(vals):
        return None
    return (code, vals)


def rodas_integrate(rhs: Callable[[float, float], float], x0: float, window_s: float):
    """The window's solution by :mod:`reflexsim.rosenbrock` at :data:`RTOL` and
    :data:`ATOL_V`: its dense output (a callable of the time, s, with a ``values(times)``
    method), end value (V), step times (s) and values (V)."""
    sol = rosenbrock.integrate(rhs, x0, window_s, rtol=RTOL, atol=ATOL_V)
    return sol, float(sol.x[-1]), sol.t, sol.x


Integrator = Callable[[Callable[[float, float], float], float, float], tuple]
_INTEGRATOR: list[Integrator] = [rodas_integrate]


def set_integrator(fn: Integrator | None = None) -> Integrator:
    """Integrate the turn-on windows with ``fn`` from now on (None: :func:`rodas_integrate`),
    e.g. to time the engine with another integrator side by side
    (``benchmarks/bench_spice.py``); returns the integrator it replaces. ``fn`` takes and
    returns what :func:`rodas_integrate` does. The cache is cleared: its windows came from
    the other integrator."""
    old = _INTEGRATOR[0]
    _INTEGRATOR[0] = rodas_integrate if fn is None else fn
    clear_cache()
    return old


class WindowedFlow:
    """``x' = f(t, x)`` for ``t < window_s`` (numeric), then ``tail`` (affine), from ``x0``.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x) -> dx/dt`` for the window (t in s from the start).
    x0 : float
        Start value (the flow is built for one start).
    window_s : float
        Length of the numeric window (s).
    tail : AffineFlow
        The scalar affine flow that holds afterwards.
    key : hashable, optional
        Identity of ``rhs`` for the integration cache (two right-hand sides with one key must
        be the same function). Default: derived from ``rhs``'s code and closure when those
        are immutable, else the window is integrated every time.
    """

    n = 1

    def __init__(self, rhs: Callable[[float, float], float], x0: float, window_s: float,
                 tail: AffineFlow, *, key: Hashable | None = None) -> None:
        self.x0 = float(x0)
        self.window_s = float(window_s)
        self.tail = tail
        self._offset = 0.0
        k = key if key is not None else _rhs_key(rhs)
        full = None if k is None else (k, self.x0, self.window_s)
        hit = None
        if full is not None:
            with _LOCK:
                hit = _CACHE.get(full)
                if hit is not None:
                    _CACHE.move_to_end(full)
                    _STATS["hits"] += 1
        if hit is not None:
            self._sol, self.x_end, self._ts, self._ys = hit
            return
        self._sol, self.x_end, self._ts, self._ys = _INTEGRATOR[0](rhs, self.x0, self.window_s)
        if full is not None:
            with _LOCK:
                _STATS["misses"] += 1
                _CACHE[full] = (self._sol, self.x_end, self._ts, self._ys)
                while len(_CACHE) > CACHE_SIZE:
                    _CACHE.popitem(last=False)

    @property
    def slowest_tau_s(self) -> float:
        """The window still to run plus the tail's longest time constant (s): a bound on how
        long the flow takes to settle, in the units of :attr:`AffineFlow.slowest_tau_s`."""
        return self.window_s + self.tail.slowest_tau_s

    def starts_at(self, x0: float) -> bool:
        """Whether the flow serves start value ``x0``: within :data:`START_RTOL` of the one
        it was built for, or, for a flow restarted inside its window (:meth:`shifted`),
        within :data:`SHIFT_ATOL_V` of the solution's value there."""
        tol = START_RTOL * max(1.0, abs(self.x0))
        if self._offset > 0.0:
            tol = max(tol, SHIFT_ATOL_V)
        return abs(x0 - self.x0) <= tol

    def _dense(self, t) -> np.ndarray:
        return self._sol.values(np.asarray(t) + self._offset)

    def _point(self, t_abs: float) -> float:
        """Dense output at ``t_abs`` (s on the integration's own clock)."""
        return self._sol(t_abs)

    def _first_up(self, ts: list[float], ys: list[float], c: float, level: float, d: float,
                  t_max: float) -> float:
        """First upward crossing of ``d (c y − level)`` along the bracket points ``ts``
        (values ``ys``), refined on the dense output; ``inf`` if none before ``t_max``."""
        def g(t: float) -> float:
            return d * (c * self._point(t) - level)

        sa = d * (c * ys[0] - level)
        for j in range(1, len(ts)):
            if ts[j - 1] >= t_max:
                break
            sb = d * (c * ys[j] - level)
            if sa < 0.0 <= sb:
                if j < len(ts) - 1:  # a step point: confirm the sign on the dense output
                    sb = g(ts[j])
                if sb == 0.0:
                    return ts[j]
                if sb > 0.0:
                    return illinois(g, ts[j - 1], sa, ts[j], sb)
            sa = sb
        return math.inf

    def shifted(self, offset_s: float) -> WindowedFlow:
        """The same trajectory restarted ``offset_s`` (s) later, without integrating again
        (a re-anchor inside the window, e.g. at a threshold on this very node)."""
        new = object.__new__(WindowedFlow)
        new.window_s = max(self.window_s - offset_s, 0.0)
        new.tail = self.tail
        new.x_end = self.x_end
        new._sol, new._ts, new._ys = self._sol, self._ts, self._ys
        new._offset = self._offset + offset_s
        new.x0 = float(np.asarray(self.at([self.x0], [offset_s]))[0, 0])
        return new

    def at(self, x0, tau) -> np.ndarray:
        """Values at times ``tau`` (s) after the start, shape (m, 1)."""
        if not self.starts_at(float(np.asarray(x0).ravel()[0])):
            raise ValueError("a windowed flow is evaluated from the start it was built for")
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        if tau.size == 1 and tau[0] <= self.window_s:  # the engine's re-anchors: one time,
            return np.array([[self._point(float(tau[0]) + self._offset)]])  # in plain floats
        out = np.empty(tau.size)
        inside = tau <= self.window_s
        if inside.any():
            out[inside] = self._dense(tau[inside])
        if (~inside).any():
            out[~inside] = self.tail.at([self.x_end], tau[~inside] - self.window_s)[:, 0]
        return out[:, None]

    def first_crossing(self, x0, thresholds: Sequence[tuple[Sequence[float], float, int]],
                       t_from: float, t_to: float) -> tuple[float, int]:
        """First crossing in ``(t_from, t_to]`` of any threshold; ``(inf, -1)`` if none."""
        best = (math.inf, -1)
        w = self.window_s
        if t_from < w:
            # Bracket on the integrator's own steps (no interpolation): its step control
            # resolves the solution's curvature to RTOL, so a level is not crossed and
            # re-crossed inside one step short of a tangency. Refine on the dense output.
            off = self._offset
            lo, hi = t_from + off, min(t_to, w) + off
            i0, i1 = np.searchsorted(self._ts, [lo, hi], side="right")
            ts = [lo, *self._ts[i0:i1].tolist()]
            ys = [self._point(lo), *self._ys[i0:i1].tolist()]
            if ts[-1] < hi:
                ts.append(hi)
                ys.append(self._point(hi))
            for k, (c, level, direction) in enumerate(thresholds):
                t = self._first_up(ts, ys, float(c[0]), float(level), float(direction),
                                   best[0] + off)
                if t - off < best[0]:
                    best = (t - off, k)
        if best[1] < 0 and t_to > w:
            t, k = self.tail.first_crossing([self.x_end], thresholds, max(t_from - w, 0.0),
                                            t_to - w)
            if k >= 0:
                best = (t + w, k)
        return best
