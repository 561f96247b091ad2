"""Exact trajectories of affine systems ``x' = A x + b`` and their threshold crossings.

Between discrete events every continuous part of the board is affine, so its trajectory is
known in closed form. :class:`AffineFlow` writes it as a sum of exponentials through the
eigen-decomposition of ``A`` (an eigenvalue 0 is an integrator, a ramp), computed once per
mode (:func:`flow` shares it between identical modes), falling back to the matrix exponential
of the augmented system when ``A`` is not safely diagonalisable.

Threshold crossings of a linear functional ``c·x`` are found without sampling:

- scalar flows: in closed form, ``t = τ·ln((x0 − x∞)/(L − x∞))``;
- real modal flows: ``c·x(t)`` is a sum of exponentials plus a ramp, ``g(t) = Σ a_j e^{λ_j t}
  + p0 + p1 t``, whose first sign change :mod:`reflexsim.expsum` finds from the critical
  points of ``g`` (by recursion down to a closed form) and a bracketed Newton iteration, in
  plain Python; before any search, :meth:`AffineFlow.quiet_for` bounds the time before which
  no level can be reached;
- complex (oscillating) and defective flows: a time grid geometric in the flow's own time
  constants brackets the crossing, refined by the Illinois method.

Single-time evaluations (:meth:`AffineFlow.at1`, :meth:`AffineFlow.value_at`) use plain
``math`` on the modal coefficients; numpy serves the many-time evaluations of recording.
Nothing here imports scipy unless a flow needs the matrix exponential.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from .expsum import BOUND_ULPS, exp_sum_roots, first_upward_crossing, illinois
from .expsum import XTOL_S as XTOL_S  # the root-finding tolerance, as before

__all__ = ["AffineFlow", "flow", "exp_sum_roots", "first_upward_crossing", "illinois"]

#: Grid points per decade of time when bracketing crossings of a complex or defective flow.
#: Between two points 10^(1/24) ≈ 1.10 apart, a sum of at most three exponentials cannot
#: cross a level twice unless the crossing is a near-tangency.
POINTS_PER_DECADE = 24
#: Largest eigenvector condition number trusted before falling back to ``expm``.
MAX_EIGEN_CONDITION = 1e8
#: Eigenvalues smaller than this (1/s) are integrators: e^{λt} stays within 2e-8 of 1 for
#: every t below 20 s.
ZERO_RATE = 1e-9
_EPS = float(np.finfo(float).eps)
#: Most Newton steps of :meth:`AffineFlow.quiet_for` after its piecewise-linear start (each
#: a valid, tighter bound; it stops earlier once past the caller's horizon, or once a step
#: gains less than :data:`QUIET_RTOL` of the bound).
QUIET_NEWTON_STEPS = 2
QUIET_RTOL = 1e-3
_mul = operator.mul
# ---------------------------------------------------------------------- flows
class AffineFlow:
    """The flow of ``x' = A x + b``.

    Parameters
    ----------
    a : array_like, shape (n, n)
        System matrix (1/s).
    b : array_like, shape (n,)
        Constant input (state units per s).
    """

    __slots__ = ("a", "b", "n", "lam", "_v", "_vinv", "_beta", "_zero", "_use_expm",
                 "_complex", "_scales", "_nz", "_zf", "_bl", "_r", "_slowest", "_lam_l",
                 "_v_l", "_vinv_l", "_bl_l", "_r_l", "_zero_l", "_a0", "_b0", "_w_cache",
                 "_modes_memo", "_growing", "_fast_first", "_quiet_memo")

    def __init__(self, a, b) -> None:
        self.a = np.atleast_2d(np.asarray(a, dtype=float))
        self.b = np.atleast_1d(np.asarray(b, dtype=float))
        self.n = self.b.size
        if self.a.shape != (self.n, self.n):
            raise ValueError(f"A has shape {self.a.shape}, b has {self.n} entries")
        if not (np.all(np.isfinite(self.a)) and np.all(np.isfinite(self.b))):
            raise FloatingPointError("non-finite entries in an affine flow")
        self._use_expm = False
        # Complex eigenvalues (an underdamped motor): the same modal form in complex
        # arithmetic, real part taken; only a defective (ill-conditioned) A needs expm.
        self._complex = False
        if self.n == 1:
            lam, v = self.a[0].copy(), np.ones((1, 1))
        else:
            lam_c, v_c = np.linalg.eig(self.a)
            if np.linalg.cond(v_c) > MAX_EIGEN_CONDITION:
                self._use_expm = True
                lam, v = lam_c.real, np.eye(self.n)
            elif np.any(lam_c.imag != 0):
                self._complex = True
                lam, v = lam_c, v_c
            else:
                lam, v = lam_c.real, v_c.real
        self.lam = lam
        self._v = v
        self._vinv = np.linalg.inv(v)
        self._beta = self._vinv @ self.b
        self._zero = np.abs(lam) <= ZERO_RATE
        self._nz = (~self._zero).astype(float)
        self._zf = self._zero.astype(float)
        self._bl = np.where(self._zero, 0.0, self._beta / np.where(self._zero, 1.0, lam))
        self._r = self._beta * self._zf
        # Fastest scale from |λ| (oscillations included), slowest from the decay rates |Re λ|.
        rates = np.abs(lam[~self._zero])
        decay = np.abs(np.real(lam[~self._zero]))
        slow = decay if decay.size and decay.min() > 0 else rates
        self._scales = (1.0 / rates.max(), 1.0 / slow.min()) if rates.size else (1.0, 1.0)
        self._slowest = float(self._scales[1]) if rates.size else 0.0
        # Plain-Python copies of the modal form for single-time evaluations and crossings.
        self._a0, self._b0 = float(self.a[0, 0]), float(self.b[0])
        self._lam_l: list[Any] = [complex(x) if self._complex else float(x)
                                  for x in np.atleast_1d(lam)]
        conv = complex if self._complex else float
        self._v_l = [[conv(x) for x in row] for row in v]
        #: The last start state's modal coordinates (start, u, o), read-only lists.
        self._modes_memo: tuple[list[float], list, list] | None = None
        self._vinv_l = [[conv(x) for x in row] for row in self._vinv]
        self._bl_l: list[Any] = [conv(x) for x in self._bl]
        self._r_l: list[Any] = [conv(x) for x in self._r]
        self._zero_l = [bool(z) for z in self._zero]
        self._w_cache: dict[tuple[float, ...], list] = {}
        #: A mode grows (a positive rate): no quiet bound. Decaying modes, fastest first.
        self._growing = any(mu > 0.0 for mu, z in zip(self._lam_l, self._zero_l, strict=True)
                            if not z) if not self._complex else True
        self._quiet_memo: tuple[tuple, list] | None = None
        self._fast_first = sorted((j for j in range(self.n) if not self._zero_l[j]),
                                  key=lambda j: -abs(self._lam_l[j]))

    @property
    def slowest_tau_s(self) -> float:
        """Longest time constant (s) of the flow's decaying modes (0 for a pure integrator):
        after twenty of them the state has settled to within e^-20 of its asymptote."""
        return self._slowest

    # ------------------------------------------------------------------ evaluation
    def _modes(self, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Modal form ``z_j(t) = u_j e^{λ_j t} + o_j + r_j t`` of the trajectory from ``x0``."""
        z0 = self._vinv @ x0
        return (z0 + self._bl) * self._nz, z0 * self._zf - self._bl, self._r

    def _modes_l(self, x0) -> tuple[list, list]:
        """:meth:`_modes` in plain Python: ``u`` and ``o`` as lists (``r`` is fixed)."""
        return self._modes_xs(x0.tolist() if isinstance(x0, np.ndarray)
                              else [float(x) for x in x0])

    def _modes_xs(self, xs: list[float]) -> tuple[list, list]:
        """:meth:`_modes_l` of a start state given as a fresh list of floats (kept)."""
        hit = self._modes_memo
        if hit is not None and hit[0] == xs:  # the engine asks again for the same anchor
            return hit[1], hit[2]
        u, o = [], []
        for row, bl, zero in zip(self._vinv_l, self._bl_l, self._zero_l, strict=True):
            z0 = sum(map(_mul, row, xs))
            if zero:
                u.append(0.0)
                o.append(z0 - bl)
            else:
                u.append(z0 + bl)
                o.append(-bl)
        self._modes_memo = (xs, u, o)
        return u, o

    def value_at(self, x0, tau: float) -> list[float]:
        """State ``tau`` s after starting from ``x0``, as a list of floats (plain ``math``;
        the cheapest single-time evaluation)."""
        if self._use_expm:
            return [float(x) for x in self.at(x0, [tau])[0]]
        if self.n == 1:
            z0 = float(x0[0])
            if self._zero_l[0]:
                return [z0 + self._r_l[0] * tau]
            bl = self._bl_l[0]
            return [(z0 + bl) * math.exp(self._lam_l[0] * tau) - bl]
        u, o = self._modes_l(x0)
        if self._complex:
            from cmath import exp as cexp
            z = [uj * cexp(lj * tau) + oj + rj * tau
                 for uj, lj, oj, rj in zip(u, self._lam_l, o, self._r_l, strict=True)]
            return [sum(map(_mul, row, z)).real for row in self._v_l]
        exp = math.exp
        z = [uj * exp(lj * tau) + oj + rj * tau
             for uj, lj, oj, rj in zip(u, self._lam_l, o, self._r_l, strict=True)]
        return [sum(map(_mul, row, z)) for row in self._v_l]

    def at1(self, x0: np.ndarray, tau: float) -> np.ndarray:
        """State (shape (n,)) ``tau`` s after starting from ``x0``: :meth:`at` for one time,
        without the array machinery (the engine asks this at every event)."""
        return np.array(self.value_at(x0, tau))

    def at(self, x0, tau) -> np.ndarray:
        """States at times ``tau`` (s) after starting from ``x0``.

        Parameters
        ----------
        x0 : array_like, shape (n,)
        tau : array_like, shape (m,), non-negative

        Returns
        -------
        ndarray, shape (m, n)
        """
        if self.n == 1 and not self._use_expm and isinstance(tau, (list, tuple)) \
                and len(tau) <= 8:
            return np.array([self.value_at(x0, float(t)) for t in tau]).reshape(len(tau), 1)
        x0 = np.asarray(x0, dtype=float)
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        if self._use_expm:
            from scipy.linalg import expm  # only defective modes need it

            m = np.zeros((self.n + 1, self.n + 1))
            m[: self.n, : self.n] = self.a
            m[: self.n, self.n] = self.b
            phi = expm(tau[:, None, None] * m[None])
            return phi[:, : self.n, : self.n] @ x0 + phi[:, : self.n, self.n]
        u, o, r = self._modes(x0)
        if self.n == 1:
            z = u[0] * np.exp(self.lam[0] * tau) + o[0] + r[0] * tau
            return z[:, None]
        z = u * np.exp(np.multiply.outer(tau, self.lam)) + o + np.multiply.outer(tau, r)
        return (z @ self._v.T).real if self._complex else z @ self._v.T

    # ------------------------------------------------------------------ crossings
    def first_crossing(self, x0, thresholds: Sequence[tuple[Sequence[float], float, int]],
                       t_from: float, t_to: float) -> tuple[float, int]:
        """First crossing in ``(t_from, t_to]`` (s after the start) of any of ``thresholds``.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            State at time 0 of the flow.
        thresholds : sequence of (c, level, direction)
            Linear functional ``c`` (shape (n,)), its level, and 1 for an upward crossing
            (from below to at-or-above) or -1 for a downward one.
        t_from, t_to : float
            Search window (s after the start).

        Returns
        -------
        (float, int)
            Crossing time and the index of the threshold crossed; ``(inf, -1)`` if none.
        """
        if not thresholds or not t_to > t_from:
            return math.inf, -1
        if not math.isfinite(t_to) and (self.n > 1 or self._use_expm):
            raise ValueError("a multi-state flow needs a finite search window")
        best = (math.inf, -1)
        if self.n == 1 and not self._use_expm:
            y = float(x0[0])
            for i, (c, level, direction) in enumerate(thresholds):
                t = self._scalar_crossing(y * c[0], c[0], level, direction, t_from, t_to)
                if t < best[0]:
                    best = (t, i)
            return best
        if self._use_expm or self._complex:
            return self._grid_crossing(np.asarray(x0, dtype=float), thresholds, t_from, t_to)
        u, o = self._modes_l(x0)
        n, lam, r = self.n, self._lam_l, self._r_l
        zero = self._zero_l
        for i, (c, level, direction) in enumerate(thresholds):
            w = self._weights(c)
            d = float(direction)
            terms = [(d * w[j] * u[j], lam[j]) for j in range(n) if not zero[j]]
            p0 = d * (sum(map(_mul, w, o)) - level)
            p1 = d * sum(map(_mul, w, r))
            t = first_upward_crossing(terms, p0, p1, t_from, min(t_to, best[0]))
            if t < best[0]:
                best = (t, i)
        return best

    def quiet_for(self, x0, thresholds: Sequence[tuple[Sequence[float], float, int]],
                  horizon: float = math.inf) -> float:
        """Time (s after the start from ``x0``) before which none of ``thresholds`` can be
        crossed; 0 where no bound applies.

        With real, non-positive rates, the functional ``g(t) = g(0) + p1 t + Σ a_j
        (e^{μ_j t} - 1)`` stays below ``F(t) = g(0) + max(p1, 0) t + Σ_{a_j < 0} |a_j|
        (1 - e^{μ_j t})`` (the terms that can only lower ``g`` are dropped), which is
        increasing and concave, and equal to ``g`` when every term raises it (a decelerating
        motor). ``F`` in turn stays below the piecewise-linear ``G(t) = g(0) + max(p1, 0) t +
        Σ |a_j| min(1, |μ_j| t)``, whose root is closed-form; Newton's method on ``F`` from
        there climbs towards ``F``'s root from below (each tangent lies above a concave
        function), so every iterate is a time before which ``g`` cannot reach 0.

        Parameters
        ----------
        x0 : array_like, shape (n,)
            Start state.
        thresholds : sequence of (c, level, direction)
            As for :meth:`first_crossing`.
        horizon : float
            Time (s after the start) the caller needs: a threshold's bound is not refined
            past it (the bound returned may then be any time at or after it).
        """
        if self.n == 1 or self._use_expm or self._complex or not thresholds \
                or self._growing:
            return 0.0
        xs = x0.tolist() if isinstance(x0, np.ndarray) else [float(x) for x in x0]
        u, _o = self._modes_xs(xs)
        exp = math.exp
        quiet = math.inf
        for d, level, cx, ramp, modes in self._quiet_prep(thresholds):
            value = 0.0
            for i, ci in cx:
                value += ci * xs[i]
            g0 = d * (value - level)
            scale = abs(value) + abs(level)
            harm: list[tuple[float, float]] = []  # (|a_j|, -mu_j), fastest first
            for j, dw, k in modes:
                a = dw * u[j]
                if a < 0.0:
                    scale -= a
                    harm.append((-a, k))
                else:
                    scale += a
            margin = BOUND_ULPS * _EPS * scale
            if g0 >= -margin:
                return 0.0
            sat = g0
            for a, _k in harm:
                sat += a
            if ramp == 0.0 and sat < -margin:
                continue  # F never reaches its level: neither does g
            # Root of G at -2 margin (so that F <= G stays below -margin there): walk the
            # breakpoints 1/k, fastest mode first.
            t, gl = 0.0, g0 + 2.0 * margin
            slope = ramp
            for a, k in harm:
                slope += a * k
            t_root = math.inf
            for a, k in harm:
                b = 1.0 / k
                g_b = gl + slope * (b - t)
                if g_b >= 0.0:
                    break
                t, gl = b, g_b
                slope -= a * k
            if slope > 0.0:
                t_root = max(t - gl / slope, 0.0)
            if not math.isfinite(t_root):
                continue
            t = t_root
            for _ in range(QUIET_NEWTON_STEPS):
                if t >= horizon:
                    break
                f, fs = g0 + ramp * t, ramp
                for a, k in harm:
                    e = exp(-k * t)
                    f += a * (1.0 - e)
                    fs += a * k * e
                if f >= -margin or fs <= 0.0:
                    break
                t_next = t - f / fs
                f_next = g0 + ramp * t_next
                for a, k in harm:
                    f_next -= a * math.expm1(-k * t_next)
                if f_next >= -margin:  # rounding at the root: keep the last safe time
                    break
                converged = t_next - t <= QUIET_RTOL * t_next
                t = t_next
                if converged:
                    break
            if t < quiet:
                quiet = t
        return quiet

    def _quiet_prep(self, thresholds) -> list[tuple[float, float, list, float, list]]:
        """Per threshold what :meth:`quiet_for` needs of the flow alone: ``(d, level, c's
        non-zero entries, max(d c·V r, 0), [(j, d (c·V)_j, -μ_j)] fastest first)``, memoised
        for the last ``thresholds``. Of several on one functional and direction only the
        nearest level is kept (the others lie beyond it)."""
        key = thresholds if type(thresholds) is tuple else tuple(thresholds)
        memo = self._quiet_memo
        if memo is not None and (memo[0] is key or memo[0] == key):
            return memo[1]
        nearest: dict[tuple[tuple[float, ...], float], float] = {}
        for c, level, direction in key:
            fkey = (tuple(float(x) for x in c), float(direction))
            lv = float(level)
            old = nearest.get(fkey)
            if old is None or (lv < old if direction > 0 else lv > old):
                nearest[fkey] = lv
        prep = []
        for (c, d), level in nearest.items():
            w = self._weights(c)
            ramp = 0.0
            for wj, rj in zip(w, self._r_l, strict=True):
                ramp += wj * rj
            prep.append((d, level, [(i, ci) for i, ci in enumerate(c) if ci != 0.0],
                         max(d * ramp, 0.0),
                         [(j, d * w[j], -self._lam_l[j]) for j in self._fast_first]))
        self._quiet_memo = (key, prep)
        return prep

    def _weights(self, c: Sequence[float]) -> list[float]:
        """``c·V`` (the functional in modal coordinates), cached per functional."""
        key = c if isinstance(c, tuple) else tuple(float(x) for x in c)
        w = self._w_cache.get(key)
        if w is None:
            key = tuple(float(x) for x in c)
            w = [sum(key[i] * self._v_l[i][j] for i in range(self.n)) for j in range(self.n)]
            self._w_cache[key] = w
        return w

    def _grid_crossing(self, x0: np.ndarray, thresholds, t_from: float, t_to: float
                       ) -> tuple[float, int]:
        """Crossings of complex or defective flows: bracket on a geometric grid, refine."""
        fast, _slow = self._scales
        # Below a hundredth of the fastest time constant every mode is linear to 1e-4, so a
        # functional crosses a level at most once there: the grid can start at that scale.
        lo = max(t_from, min(fast / 100.0, t_to))
        hi = max(t_to, lo * 10.0)
        n_pts = int(POINTS_PER_DECADE * max(1.0, math.log10(hi / lo))) + 2
        grid = lo * np.exp(_unit_grid(n_pts) * math.log(hi / lo))
        grid = np.concatenate(([t_from], grid[(grid > t_from) & (grid < t_to)], [t_to]))
        cmat = np.array([c for c, _, _ in thresholds], dtype=float)
        levels = np.array([lv for _, lv, _ in thresholds], dtype=float)
        dirs = np.array([d for _, _, d in thresholds], dtype=float)
        s = dirs * (self.at(x0, grid) @ cmat.T - levels)  # (m, K)
        hits = (s[:-1] < 0) & (s[1:] >= 0)
        best = (math.inf, -1)
        for k in range(len(thresholds)):
            idx = np.flatnonzero(hits[:, k])
            if idx.size == 0:
                continue
            j = int(idx[0])
            if grid[j] >= best[0]:
                continue
            if s[j + 1, k] == 0:
                t = float(grid[j + 1])
            else:
                ck, lk, dk = cmat[k].tolist(), float(levels[k]), float(dirs[k])

                def g(t: float, ck=ck, lk=lk, dk=dk) -> float:
                    x = self.value_at(x0, t)
                    return dk * (sum(ci * xi for ci, xi in zip(ck, x, strict=True)) - lk)

                t = illinois(g, float(grid[j]), float(s[j, k]), float(grid[j + 1]),
                             float(s[j + 1, k]))
            if t < best[0]:
                best = (t, k)
        return best

    def _scalar_crossing(self, y0: float, c: float, level: float, direction: int,
                         t_from: float, t_to: float) -> float:
        a = self._a0
        bb = self._b0 * c
        if abs(a) <= ZERO_RATE:
            if bb == 0.0:
                return math.inf
            t = (level - y0) / bb
        else:
            y_inf = -bb / a
            if y0 == y_inf or (level - y_inf) / (y0 - y_inf) <= 0:
                return math.inf
            t = math.log((level - y_inf) / (y0 - y_inf)) / a
        if not (t_from < t <= t_to) or not math.isfinite(t):
            return math.inf
        # The value must be moving the right way at the crossing.
        if direction * (a * level + bb) <= 0:
            return math.inf
        return t


@lru_cache(maxsize=512)
def _unit_grid(n: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


@lru_cache(maxsize=4096)
def _cached(a_bytes: bytes, b_bytes: bytes, n: int) -> AffineFlow:
    a = np.frombuffer(a_bytes, dtype=float).reshape(n, n)
    b = np.frombuffer(b_bytes, dtype=float)
    return AffineFlow(a, b)


def flow(a, b) -> AffineFlow:
    """An :class:`AffineFlow`, shared between identical ``(A, b)`` (modes recur, e.g. PWM)."""
    a = np.ascontiguousarray(np.atleast_2d(a), dtype=float)
    b = np.ascontiguousarray(np.atleast_1d(b), dtype=float)
    return _cached(a.tobytes(), b.tobytes(), b.size)
