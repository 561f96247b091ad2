"""Sign changes of exponential sums ``g(t) = Σ a_j e^{μ_j t} + p0 + p1 t``, without sampling.

The crossing search of :mod:`reflexsim.linear` writes a functional of an affine trajectory in
this form. Its derivative has one term fewer (after factoring out the slowest exponential), so
the critical points of ``g`` follow by recursion down to a closed form; ``g`` is monotone
between them, and the first bracketed sign change is refined by a bracketed Newton iteration on
the closed form and its slope. :func:`illinois` refines a bracketed root of any function (the
complex and defective flows' grid search). Plain Python (``math``), no numpy.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence

__all__ = ["exp_sum_roots", "first_upward_crossing", "illinois", "XTOL_S", "BOUND_ULPS",
           "ILLINOIS_MAX_ITER"]

#: Absolute (s) and relative parts of the root-finding tolerance: the crossing is bracketed to
#: ``XTOL_S + 4 ε t``, the resolution of a double at ~0.1–20 s of simulated time.
XTOL_S = 1e-15
_EPS = sys.float_info.epsilon
#: Rounding margin of the window bounds of :func:`first_upward_crossing`, in ulps of the
#: largest term: the sums behind each bound round to a few ulps each.
BOUND_ULPS = 16.0
#: Iterations of :func:`illinois` before it halves the bracket unconditionally (never reached
#: in practice: the method converges superlinearly, ~10 evaluations to full precision).
ILLINOIS_MAX_ITER = 100



def illinois(f: Callable[[float], float], a: float, fa: float, b: float, fb: float,
             xtol: float = XTOL_S) -> float:
    """Root of ``f`` bracketed by ``fa < 0 <= fb`` (``fa = f(a)``, ``fb = f(b)``), by the
    Illinois (modified regula falsi) method.

    Returns
    -------
    float
        The end ``b`` of the final bracket, a point where ``f >= 0``, within
        ``xtol + 4 ε |b|`` of the root.
    """
    side = 0
    for it in range(2 * ILLINOIS_MAX_ITER):
        if abs(b - a) <= xtol + 4.0 * _EPS * abs(b):
            break
        if it < ILLINOIS_MAX_ITER and fb != fa:
            c = (a * fb - b * fa) / (fb - fa)
            if not (min(a, b) < c < max(a, b)):
                c = 0.5 * (a + b)
        else:
            c = 0.5 * (a + b)
        fc = f(c)
        if fc >= 0.0:
            b, fb = c, fc
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            a, fa = c, fc
            if side == -1:
                fb *= 0.5
            side = -1
    return b


def _eval(terms: Sequence[tuple[float, float]], p0: float, p1: float, t: float) -> float:
    v = p0 + p1 * t
    exp = math.exp
    for a, mu in terms:
        v += a * exp(mu * t)
    return v


def _slope(terms: Sequence[tuple[float, float]], p1: float, t: float) -> float:
    v = p1
    exp = math.exp
    for a, mu in terms:
        v += a * mu * exp(mu * t)
    return v


def _refine(terms: Sequence[tuple[float, float]], p0: float, p1: float, a: float, ga: float,
            b: float, gb: float) -> float:
    """Root of ``g`` (see :func:`exp_sum_roots`) bracketed by ``ga < 0 <= gb``, ``g``
    monotone on ``[a, b]``: Newton's method on the closed-form slope, kept inside the
    bracket, bisecting (geometrically across decades) where a step would leave it or not
    halve the error. Returns the bracket's end ``b`` (``g >= 0``) within ``XTOL_S + 4 ε b``.
    """
    x, gx = (a, ga) if -ga < gb else (b, gb)
    dx_old = b - a
    for _ in range(ILLINOIS_MAX_ITER):
        tol = XTOL_S + 4.0 * _EPS * abs(b)
        if b - a <= tol:
            break
        d = _slope(terms, p1, x)
        xn = x - gx / d if d != 0.0 else math.nan
        if abs(xn - x) < 0.5 * tol:
            # Converged from one side (the Newton step may even round back onto x): one step
            # across closes the bracket.
            xn = min(max(x + (tol if gx < 0.0 else -tol), a), b)
            dx_old = tol
        elif not (a < xn < b) or abs(2.0 * gx) > abs(dx_old * d):
            xn = math.sqrt(a * b) if a > 0.0 and b > 4.0 * a else 0.5 * (a + b)
            dx_old = abs(xn - x)
        else:
            dx_old = abs(xn - x)
        x, gx = xn, _eval(terms, p0, p1, xn)
        if gx >= 0.0:
            b, gb = x, gx
        else:
            a, ga = x, gx
    return b


def _derivative(terms: Sequence[tuple[float, float]], p1: float
                ) -> tuple[list[tuple[float, float]], float, float]:
    """Terms of a function with the same zeros as ``g'``, one term fewer than ``g``.

    With a ramp, ``g' = Σ a μ e^{μt} + p1``. Without, ``g' = Σ a μ e^{μt}``; dividing by
    ``e^{μ_max t}`` (which does not change its zeros) turns one term into a constant and keeps
    every other exponent ``≤ 0``, so nothing overflows.
    """
    d = [(a * mu, mu) for a, mu in terms if a * mu != 0.0]
    if p1 != 0.0 or not d:
        return d, p1, 0.0
    mu_max = max(mu for _, mu in d)
    const = sum(a for a, mu in d if mu == mu_max)
    return [(a, mu - mu_max) for a, mu in d if mu != mu_max], const, 0.0


def exp_sum_roots(terms: Sequence[tuple[float, float]], p0: float, p1: float, lo: float,
                  hi: float) -> list[float]:
    """Sign changes of ``g(t) = Σ a_j e^{μ_j t} + p0 + p1 t`` in ``(lo, hi)``, increasing.

    Parameters
    ----------
    terms : sequence of (a, mu)
        Coefficients and distinct rates (1/s) of the exponentials (``mu ≠ 0``).
    p0, p1 : float
        Constant and ramp coefficient (units of g, and per s).
    lo, hi : float
        Open search interval (s), finite.

    Returns
    -------
    list of float
        Each time where ``g`` changes sign (an exact zero at a critical point included),
        within :data:`XTOL_S` ``+ 4 ε t``. A zero where ``g`` only touches 0 is not one.
    """
    terms = [(a, mu) for a, mu in terms if a != 0.0]
    if not terms:
        if p1 == 0.0:
            return []
        t = -p0 / p1
        return [t] if lo < t < hi else []
    if len(terms) == 1 and p1 == 0.0:
        a, mu = terms[0]
        q = -p0 / a
        if q <= 0.0:
            return []
        t = math.log(q) / mu
        return [t] if lo < t < hi else []
    dterms, dp0, dp1 = _derivative(terms, p1)
    pts = [lo, *exp_sum_roots(dterms, dp0, dp1, lo, hi), hi]
    vals = [_eval(terms, p0, p1, t) for t in pts]
    out = []
    for i in range(len(pts) - 1):
        ga, gb = vals[i], vals[i + 1]
        if i > 0 and ga == 0.0:
            out.append(pts[i])
        elif ga * gb < 0.0:
            if gb > 0.0:
                out.append(_refine(terms, p0, p1, pts[i], ga, pts[i + 1], gb))
            else:
                neg = [(-c, mu) for c, mu in terms]
                out.append(_refine(neg, -p0, -p1, pts[i], -ga, pts[i + 1], -gb))
    return out


def first_upward_crossing(terms: Sequence[tuple[float, float]], p0: float, p1: float,
                          t_from: float, t_to: float) -> float:
    """First time in ``(t_from, t_to]`` where ``g`` (see :func:`exp_sum_roots`) goes from
    below 0 to at or above it; ``inf`` if none. The time returned has ``g >= 0``."""
    terms = [(a, mu) for a, mu in terms if a != 0.0]
    if not terms and p1 == 0.0:
        return math.inf
    # Modal bound: with every rate <= 0, |a e^{μt}| <= |a| e^{μ t_from} on the window, so g
    # stays below 0 if the bound does (most armed thresholds are far from their levels).
    if t_from >= 0.0 and all(mu <= 0.0 for _, mu in terms):
        exp = math.exp
        decay = [exp(mu * t_from) for _, mu in terms]
        upper = p0 + max(p1 * t_from, p1 * t_to) + sum(abs(a) * e for (a, _), e
                                                         in zip(terms, decay, strict=True))
        if upper < 0.0:
            return math.inf
        # Slope bound over a short window (a PWM period, say): |g'| <= |p1| + Σ|a μ| e^{μ t}
        # <= |p1| + Σ|a μ| e^{μ t_from}, so g stays below g(t_from) + (t_to - t_from) times
        # that; a margin of a few ulps of the terms covers the rounding of the sums.
        g0 = p0 + p1 * t_from
        slope = abs(p1)
        scale = abs(p0) + abs(p1 * t_from)
        for (a, mu), e in zip(terms, decay, strict=True):
            g0 += a * e
            slope += abs(a * mu) * e
            scale += abs(a) * e
        if g0 + (t_to - t_from) * slope < -BOUND_ULPS * _EPS * scale:
            return math.inf
    dterms, dp0, dp1 = _derivative(terms, p1)
    pts = [t_from, *exp_sum_roots(dterms, dp0, dp1, t_from, t_to), t_to]
    ga = _eval(terms, p0, p1, t_from)
    for i in range(len(pts) - 1):
        gb = _eval(terms, p0, p1, pts[i + 1])
        if ga < 0.0 <= gb:
            if gb == 0.0:
                return pts[i + 1]
            return _refine(terms, p0, p1, pts[i], ga, pts[i + 1], gb)
        ga = gb
    return math.inf
