"""A scalar flow that is nonlinear for a while, then affine: the FET inverter's turn-on.

While the 2N7000 turns on, its drain current depends nonlinearly on the drain voltage and on
a gate voltage that is still rising, so the drain has no closed form. :class:`WindowedFlow`
integrates it numerically (``solve_ivp``, dense output, tight tolerances) over a short window
and continues with an exact :class:`~reflexsim.linear.AffineFlow` afterwards. It offers the
same ``at`` and ``first_crossing`` as an affine flow, so the engine treats both alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .linear import AffineFlow

__all__ = ["WindowedFlow"]

#: Relative and absolute (V) tolerances of the window's integration: 0.1 µV on a 5 V swing
#: moves the drain's threshold crossings by well under a picosecond.
RTOL, ATOL_V = 1e-7, 1e-7
#: Grid points over the window used to bracket crossings before refining on the dense output.
WINDOW_POINTS = 400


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
    """

    n = 1

    def __init__(self, rhs: Callable[[float, float], float], x0: float, window_s: float,
                 tail: AffineFlow) -> None:
        self.x0 = float(x0)
        self.window_s = float(window_s)
        self.tail = tail
        sol = solve_ivp(lambda t, y: [rhs(t, y[0])], (0.0, self.window_s), [self.x0],
                        method="LSODA", rtol=RTOL, atol=ATOL_V, dense_output=True)
        if not sol.success:
            raise FloatingPointError(f"turn-on integration failed: {sol.message}")
        dense = sol.sol
        self._sol = dense
        self.x_end = float(sol.y[0, -1])

    @property
    def slowest_tau_s(self) -> float:
        """The window still to run plus the tail's longest time constant (s): a bound on how
        long the flow takes to settle, in the units of :attr:`AffineFlow.slowest_tau_s`."""
        return self.window_s + self.tail.slowest_tau_s

    def shifted(self, offset_s: float) -> WindowedFlow:
        """The same trajectory restarted ``offset_s`` (s) later, without integrating again
        (a re-anchor inside the window, e.g. at a threshold on this very node)."""
        new = object.__new__(WindowedFlow)
        new.window_s = max(self.window_s - offset_s, 0.0)
        new.tail = self.tail
        new.x_end = self.x_end
        base = self._sol
        new._sol = lambda t, base=base, d=offset_s: base(np.asarray(t) + d)
        new.x0 = float(np.asarray(self.at([self.x0], [offset_s]))[0, 0])
        return new

    def at(self, x0, tau) -> np.ndarray:
        """Values at times ``tau`` (s) after the start, shape (m, 1)."""
        if abs(float(np.asarray(x0).ravel()[0]) - self.x0) > 1e-12 * max(1.0, abs(self.x0)):
            raise ValueError("a windowed flow is evaluated from the start it was built for")
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        out = np.empty(tau.size)
        inside = tau <= self.window_s
        if inside.any():
            out[inside] = self._sol(tau[inside])[0]
        if (~inside).any():
            out[~inside] = self.tail.at([self.x_end], tau[~inside] - self.window_s)[:, 0]
        return out[:, None]

    def first_crossing(self, x0, thresholds: Sequence[tuple[Sequence[float], float, int]],
                       t_from: float, t_to: float) -> tuple[float, int]:
        """First crossing in ``(t_from, t_to]`` of any threshold; ``(inf, -1)`` if none."""
        best = (math.inf, -1)
        w = self.window_s
        if t_from < w:
            grid = np.linspace(t_from, min(t_to, w), WINDOW_POINTS)
            vals = self.at(x0, grid)[:, 0]
            for k, (c, level, direction) in enumerate(thresholds):
                s = direction * (c[0] * vals - level)
                idx = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
                if idx.size:
                    j = int(idx[0])
                    t = brentq(lambda t, c=c, lv=level: c[0] * float(self._sol(t)[0]) - lv,
                               grid[j], grid[j + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps)
                    if t < best[0]:
                        best = (float(t), k)
        if best[1] < 0 and t_to > w:
            t, k = self.tail.first_crossing([self.x_end], thresholds, max(t_from - w, 0.0),
                                            t_to - w)
            if k >= 0:
                best = (t + w, k)
        return best
