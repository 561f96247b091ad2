"""A scalar stiff integrator in plain Python: Rodas3 with step control and dense output.

:class:`~reflexsim.nonlinear.WindowedFlow` integrates one scalar equation ``x' = f(t, x)``
over a short window (the FET's turn-on: a drain that falls in nanoseconds, then sits on a
time constant of a few hundred picoseconds for the rest of a window a thousand times longer:
stiff). This module does that without scipy, whose import alone costs a third of a second at
the start of every ``reflexsim race`` process.

The method is the Rosenbrock method Rodas3 (Sandu et al., *Atmospheric Environment* 31,
1997; Hairer and Wanner, *Solving ODEs II*, §IV.7): four stages, order 3, an embedded order-2
solution for the error estimate, stiffly accurate and L-stable (a step of any length damps a
fast decaying mode to zero, so the step follows the accuracy the solution needs, not the
fastest time constant). The Jacobian ``∂f/∂x`` and ``∂f/∂t`` are forward differences at the
start of each step (two evaluations of ``f``; a rejected step keeps them). Each accepted step
keeps its end value and slope; between them the dense output is the cubic Hermite
interpolant, third order like the method, continuous with a continuous slope. A stiff step
can land on the right value beyond a fast transient it jumped over, with a cubic between its
ends that is far off, so a step is accepted only when the interpolant's error estimated from
its defect at the midpoint (one more evaluation) is within the tolerance too.
"""

from __future__ import annotations

import math
import sys
from bisect import bisect_right
from collections.abc import Callable

import numpy as np

__all__ = ["Solution", "integrate", "step", "GAMMA", "SAFETY", "FAC_MIN", "FAC_MAX"]

#: Rodas3's diagonal coefficient: every stage solves ``(1/(γh) − J) k = ...``.
GAMMA = 0.5
#: Step size control: the next step is ``h · SAFETY · err^(−1/3)`` (the embedded estimate is
#: third order in ``h``), within ``[FAC_MIN, FAC_MAX]`` times the last (never growing right
#: after a rejection).
SAFETY, FAC_MIN, FAC_MAX = 0.9, 0.2, 5.0
#: Relative step of the forward differences (√ε: truncation and rounding balanced).
_FD = math.sqrt(sys.float_info.epsilon)
#: First step as a fraction of the interval when none is given (the control adapts it).
_H0_FRACTION = 1e-3


class Solution:
    """Dense output of :func:`integrate`: the accepted step points and a cubic Hermite
    interpolant between them.

    Attributes
    ----------
    t : numpy.ndarray
        Step points (s, or the unit of the integration's time), increasing, from 0.
    x : numpy.ndarray
        Solution at the step points.
    dxdt : numpy.ndarray
        ``f(t, x)`` at the step points (units of ``x`` per unit of time).
    nfev : int
        Evaluations of ``f`` the integration took.
    """

    __slots__ = ("t", "x", "dxdt", "nfev", "_t", "_x", "_f")

    def __init__(self, t: list[float], x: list[float], f: list[float], nfev: int) -> None:
        self._t, self._x, self._f = t, x, f  # lists: fast single-point evaluation
        self.t = np.array(t, dtype=float)
        self.x = np.array(x, dtype=float)
        self.dxdt = np.array(f, dtype=float)
        self.nfev = nfev

    def __call__(self, t: float) -> float:
        """The interpolant at one time ``t`` (clamped to the integrated interval's steps:
        outside it, the first or last step's cubic is extended)."""
        ts = self._t
        i = min(max(bisect_right(ts, t) - 1, 0), len(ts) - 2)
        h = ts[i + 1] - ts[i]
        th = (t - ts[i]) / h
        x0, x1 = self._x[i], self._x[i + 1]
        return ((1.0 - th) * x0 + th * x1 + th * (th - 1.0) * (
            (1.0 - 2.0 * th) * (x1 - x0) + (th - 1.0) * h * self._f[i]
            + th * h * self._f[i + 1]))

    def values(self, t) -> np.ndarray:
        """The interpolant at the times ``t`` (array-like), element-wise."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        t0 = self.t[i]
        h = self.t[i + 1] - t0
        th = (t - t0) / h
        x0, x1 = self.x[i], self.x[i + 1]
        return ((1.0 - th) * x0 + th * x1 + th * (th - 1.0) * (
            (1.0 - 2.0 * th) * (x1 - x0) + (th - 1.0) * h * self.dxdt[i]
            + th * h * self.dxdt[i + 1]))


def step(f: Callable[[float, float], float], t: float, x: float, fx: float, jac: float,
         dfdt: float, h: float) -> tuple[float, float]:
    """One Rodas3 step of length ``h`` from ``(t, x)``.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> dx/dt``.
    t, x, fx : float
        Start time, value and ``f(t, x)``.
    jac, dfdt : float
        ``∂f/∂x`` and ``∂f/∂t`` at the start.
    h : float
        Step (> 0).

    Returns
    -------
    (float, float)
        The third-order value at ``t + h`` and the error estimate (its difference from the
        embedded second-order value).
    """
    g = 1.0 / (GAMMA * h) - jac
    k1 = (fx + 0.5 * h * dfdt) / g
    k2 = (fx + 4.0 / h * k1 + 1.5 * h * dfdt) / g
    y3 = x + 2.0 * k1
    k3 = (f(t + h, y3) + (k1 - k2) / h) / g
    y4 = y3 + k3
    k4 = (f(t + h, y4) + (k1 - k2 - 8.0 / 3.0 * k3) / h) / g
    return y4 + k4, k4  # stiffly accurate: the last stage plus its correction


def integrate(f: Callable[[float, float], float], x0: float, t_end: float, *, rtol: float,
              atol: float, h0: float | None = None, max_steps: int = 100_000) -> Solution:
    """Integrate ``x' = f(t, x)`` from ``x(0) = x0`` to ``t_end`` with Rodas3.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> dx/dt`` on floats.
    x0 : float
        Start value.
    t_end : float
        End of the interval (> 0, the unit of ``t``).
    rtol, atol : float
        Per-step tolerances, on the embedded error estimate and on the dense output's
        midpoint error estimate: ``|err| <= atol + rtol |x|`` (``atol`` in the unit of
        ``x``).
    h0 : float, optional
        First step; default a thousandth of the interval.
    max_steps : int
        Attempted steps before giving up.

    Returns
    -------
    Solution
        Step points, values, slopes and the dense output.

    Raises
    ------
    FloatingPointError
        A non-finite value, a step below the time's resolution, or more than ``max_steps``
        attempts.
    """
    if not t_end > 0.0 or not math.isfinite(t_end):
        raise ValueError(f"t_end must be a positive finite time, got {t_end!r}")
    if not (rtol > 0.0 and atol > 0.0):
        raise ValueError(f"rtol and atol must be positive, got {rtol!r}, {atol!r}")
    t, x = 0.0, float(x0)
    fx = f(t, x)
    nfev = 1
    ts, xs, fs = [t], [x], [fx]
    h = t_end * _H0_FRACTION if h0 is None else min(float(h0), t_end)
    new_start, rejected = True, False
    jac = dfdt = 0.0
    eps4 = 4.0 * sys.float_info.epsilon
    for _ in range(max_steps):
        if new_start:  # ∂f/∂x and ∂f/∂t at the step's start, by forward differences
            dx = _FD * max(abs(x), atol / rtol)
            jac = (f(t, x + dx) - fx) / dx
            dt = _FD * max(t, h)
            dfdt = (f(t + dt, x) - fx) / dt
            nfev += 2
            new_start = False
        last = t + h >= t_end * (1.0 - eps4)
        if last:
            h = t_end - t
        xn, est = step(f, t, x, fx, jac, dfdt, h)
        t_n = t_end if last else t + h
        scale = atol + rtol * max(abs(x), abs(xn))
        err = abs(est) / scale
        err_dense = 0.0
        f_n = math.nan
        if err <= 1.0:
            f_n = f(t_n, xn)
            err_dense = _dense_error(f, t, x, fx, xn, f_n, h, jac) / scale
            nfev += 4
        else:
            nfev += 2
        worst = max(err, err_dense)
        if worst <= 1.0 and math.isfinite(f_n):
            t, x, fx = t_n, xn, f_n
            ts.append(t)
            xs.append(x)
            fs.append(fx)
            if last:
                return Solution(ts, xs, fs, nfev)
            fac = FAC_MAX if worst == 0.0 else SAFETY * worst ** (-1.0 / 3.0)
            h *= min(1.0 if rejected else FAC_MAX, max(FAC_MIN, fac))
            new_start, rejected = True, False
            continue
        fac = max(FAC_MIN, SAFETY * worst ** (-1.0 / 3.0)) if math.isfinite(worst) else FAC_MIN
        h *= min(fac, 1.0 - FAC_MIN)
        rejected = True
        if h <= eps4 * max(t, t_end * _H0_FRACTION):
            raise FloatingPointError(f"step size underflow at t = {t:.9g}")
    raise FloatingPointError(f"more than {max_steps} attempted steps (stopped at t = {t:.9g})")


def _dense_error(f: Callable[[float, float], float], t: float, x: float, fx: float,
                 xn: float, fn: float, h: float, jac: float) -> float:
    """Error estimate (units of ``x``) of the step's cubic Hermite interpolant at its
    midpoint, from its defect there.

    The interpolant ``p`` matches the solution's values and slopes at both ends; its error
    ``e = p − x`` is flat at the midpoint (``e' = 0`` to leading order), so the defect
    ``d = p' − f(t, p) ≈ −J e`` there gives ``e ≈ −d / J``. Between steps that cross a fast
    transient (a stiff step may jump over the drain's fall and land on the slow solution
    behind it), the end points are right and the cubic between them is not; the defect shows
    it. ``|J|`` is taken at the step's start, at least ``2/h`` (where ``J`` is small the
    method's own estimate controls the step): for the FET's turn-on the conductance only
    grows along a step, so the start's ``|J|`` underestimates the midpoint's and the estimate
    errs on the safe side.
    """
    pm = 0.5 * (x + xn) + 0.125 * h * (fx - fn)
    dpm = 1.5 * (xn - x) / h - 0.25 * (fx + fn)
    d = dpm - f(t + 0.5 * h, pm)
    return abs(d) / max(abs(jac), 2.0 / h)
