"""Exact trajectories of affine systems ``x' = A x + b`` and their threshold crossings.

Between discrete events every continuous part of the board is affine, so its trajectory is
known in closed form. :class:`AffineFlow` writes it as a sum of exponentials through the
eigen-decomposition of ``A`` (an eigenvalue 0 is an integrator, a ramp), falling back to the
matrix exponential of the augmented system when ``A`` is not safely diagonalisable or has
complex eigenvalues. Threshold crossings of linear functionals ``c·x`` are found analytically
for scalar flows; otherwise they are bracketed on a time grid geometric in the flow's own
time constants and refined with Brent's method on the closed form. The cost of a search does
not depend on how long the segment is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

__all__ = ["AffineFlow", "flow"]

#: Grid points per decade of time when bracketing crossings of a multi-state flow. Between
#: two points 10^(1/24) ≈ 1.10 apart, a sum of at most three real exponentials cannot cross a
#: level twice unless the crossing is a near-tangency.
POINTS_PER_DECADE = 24
#: Largest eigenvector condition number trusted before falling back to ``expm``.
MAX_EIGEN_CONDITION = 1e8
#: Eigenvalues smaller than this (1/s) are integrators: e^{λt} stays within 2e-8 of 1 for
#: every t below 20 s.
ZERO_RATE = 1e-9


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
                 "_complex", "_scales", "_nz", "_zf", "_bl", "_r")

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

    @property
    def slowest_tau_s(self) -> float:
        """Longest time constant (s) of the flow's decaying modes (0 for a pure integrator):
        after twenty of them the state has settled to within e^-20 of its asymptote."""
        return self._scales[1] if np.any(~self._zero) else 0.0

    # ------------------------------------------------------------------ evaluation
    def _modes(self, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Modal form ``z_j(t) = u_j e^{λ_j t} + o_j + r_j t`` of the trajectory from ``x0``."""
        z0 = self._vinv @ x0
        return (z0 + self._bl) * self._nz, z0 * self._zf - self._bl, self._r

    def at1(self, x0: np.ndarray, tau: float) -> np.ndarray:
        """State (shape (n,)) ``tau`` s after starting from ``x0``: :meth:`at` for one time,
        without the array machinery (the engine asks this at every event)."""
        if self._use_expm or self._complex:
            return self.at(x0, [tau])[0]
        if self.n == 1:
            z0 = float(x0[0])
            lam, bl = float(self.lam[0]), float(self._bl[0])
            if self._zero[0]:
                return np.array([z0 + float(self._r[0]) * tau])
            return np.array([(z0 + bl) * math.exp(lam * tau) - bl])
        z0 = self._vinv @ x0
        z = (z0 + self._bl) * self._nz * np.exp(self.lam * tau) + z0 * self._zf - self._bl \
            + self._r * tau
        return self._v @ z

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
        x0 = np.asarray(x0, dtype=float)
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        if self._use_expm:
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
        x0 = np.asarray(x0, dtype=float)
        if self.n == 1 and not self._use_expm:
            best = (math.inf, -1)
            for i, (c, level, direction) in enumerate(thresholds):
                t = self._scalar_crossing(float(x0[0]) * c[0], c[0], level, direction, t_from,
                                          t_to)
                if t < best[0]:
                    best = (t, i)
            return best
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
            t = self._refine(x0, cmat[k], levels[k], grid[j], grid[j + 1], s[j + 1, k] == 0)
            if t < best[0]:
                best = (t, k)
        return best

    def _refine(self, x0: np.ndarray, c: np.ndarray, level: float, t_a: float, t_b: float,
                exact_b: bool) -> float:
        if exact_b:
            return float(t_b)
        if self._use_expm or self._complex:
            def g(t: float) -> float:
                return float(self.at(x0, [t])[0] @ c - level)
        else:
            u, o, r = self._modes(x0)
            w = c @ self._v
            cu = (w * u).tolist()
            cr = float(w @ r)
            c0 = float(w @ o) - level
            lam = self.lam.tolist()
            exp = math.exp

            def g(t: float) -> float:
                return sum(ci * exp(li * t) for ci, li in zip(cu, lam, strict=True)) + c0 + cr * t

        return float(brentq(g, t_a, t_b, xtol=1e-15, rtol=4 * np.finfo(float).eps))

    def _scalar_crossing(self, y0: float, c: float, level: float, direction: int,
                         t_from: float, t_to: float) -> float:
        a = float(self.a[0, 0])
        bb = float(self.b[0]) * c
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
