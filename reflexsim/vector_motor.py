"""The running motor of the vectorised reflex path: ``[i, ω]`` as a 2×2 affine system per
variant, ``θ = ∫ω`` in closed form, and the crossings the reflex path needs.

The matrix exponential is written per variant with Sylvester's formula (a divided difference
where the eigenvalues nearly meet, complex arithmetic where they are complex). Two ways to
find the crossings share it:

- the general one (any modes): the sign of ``θ − level`` and of ``di/dt`` on one shared
  geometric time grid brackets the first crossing, refined by vectorised Newton steps with a
  bisection safeguard (:meth:`Running.cross_theta`, :meth:`Running.peak_time`);
- the fast one, for real, well separated modes (the usual overdamped motor): θ is strictly
  increasing (``ω(0) = 0``, ``ω'(0) ≥ 0`` and ``ω'`` a sum of two real exponentials has at
  most one zero, so ``ω > 0`` after the start), so Newton's method from the asymptote
  ``x_ω t − w·d₀`` needs no grid and runs only on the variants not yet converged
  (:meth:`Running.cross_theta_fast`); the current's peak solves
  ``c₁ e^{λ₁t} + c₂ e^{λ₂t} = 0`` in closed form and ``∫i² dt`` is a sum of exponential
  integrals (:meth:`Running.peak_time_fast`, :meth:`Running.sq_integral_fast`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Running", "refine_first_zero", "GRID_POINTS_PER_DECADE", "GRID_T_MIN_S",
           "MAX_ITER", "SEPARATION_MIN"]

#: Shared bracketing grid of the general crossings: points per decade. θ is monotone while
#: the motor runs (ω > 0) and di/dt of the overdamped [i, ω] changes sign once, so the grid
#: only has to bracket the first sign change; Newton/bisection does the rest.
GRID_POINTS_PER_DECADE = 6
#: First grid time after break-away (s); far below the electrical time constant (~60 µs).
GRID_T_MIN_S = 1e-10
#: Newton/bisection iterations at most (each iteration at least halves a bracket).
MAX_ITER = 200
#: The fast closed forms need ``λ₁ − λ₂ ≥ SEPARATION_MIN · |λ₂|``: their coefficients grow as
#: ``1/(λ₁ − λ₂)``, so at 1e-3 at most three of the sixteen digits cancel.
SEPARATION_MIN = 1e-3
_EPS = np.finfo(float).eps


def _e2_d(l1, l2, dl, t):
    """``e^{λ₂t}`` and ``D(t) = (e^{λ₁t} − e^{λ₂t})/(λ₁ − λ₂)`` (broadcasting arrays)."""
    e2 = np.exp(l2 * t)
    d = (np.exp(l1 * t) - e2) / dl
    z = dl * t
    small = np.abs(z) <= 0.5
    if small.any():
        # Nearly equal modes: the divided difference without cancellation.
        zs = z[small]
        with np.errstate(invalid="ignore", divide="ignore"):
            phi = np.where(zs == 0, 1.0, np.expm1(zs) / np.where(zs == 0, 1.0, zs))
        d[small] = np.broadcast_to(t, z.shape)[small] * e2[small] * phi
    return e2, d


class Running:
    """Closed form of the running motor ``[i, ω]`` (2×2 affine) and ``θ = ∫ω`` per variant.

    Parameters
    ----------
    a : numpy.ndarray
        ``(N, 2, 2)`` system matrices (1/s and their mixed units).
    b2 : numpy.ndarray
        ``(N, 2)`` constant terms (A/s, rad/s²).
    x0 : numpy.ndarray
        ``(N, 2)`` state ``[i (A), ω (rad/s)]`` at break-away.
    """

    def __init__(self, a, b2, x0):
        self.a = a
        self.b2 = b2
        self.x_inf = -np.linalg.solve(a, b2[..., None])[..., 0]
        d0 = x0 - self.x_inf
        tr = a[:, 0, 0] + a[:, 1, 1]
        det = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
        s = 0.5 * tr
        disc = s * s - det
        # Real modes (the usual, overdamped motor) stay in cheaper real arithmetic.
        self.real = bool(np.all(disc >= 0))
        root = np.sqrt(disc) if self.real else np.sqrt(disc.astype(complex))
        self.l1 = s + root  # slow mode
        self.l2 = s - root  # fast mode
        self.delta = self.l1 - self.l2
        eye = np.eye(2)[None]
        g = np.einsum("nij,nj->ni", a - self.l2[:, None, None] * eye, d0.astype(root.dtype))
        w = np.stack([-a[:, 1, 0], a[:, 0, 0]], axis=1) / det[:, None]  # row ω of A⁻¹
        self.d0, self.g = d0, g
        self.wd0 = np.einsum("ni,ni->n", w, d0)
        self.wg = np.einsum("ni,ni->n", w.astype(root.dtype), g)
        #: The fast closed forms apply (real, well separated modes for every variant).
        self.fast = self.real and bool(np.all(self.delta >= SEPARATION_MIN
                                              * np.abs(self.l2)))

    @staticmethod
    def _col(x, t):
        """Per-variant constant ``x`` shaped to broadcast against ``t`` ((N,) or (N, K))."""
        return x[:, None] if np.ndim(t) == 2 else x

    def state(self, t):
        """``(i, ω, θ)`` at times ``t`` (s) after break-away, shape (N,) or (N, K)."""
        c = self._col
        e2, d = _e2_d(c(self.l1, t), c(self.l2, t), c(self.delta, t), t)
        x_i, x_w = c(self.x_inf[:, 0], t), c(self.x_inf[:, 1], t)
        i = x_i + (c(self.d0[:, 0], t) * e2 + c(self.g[:, 0], t) * d).real
        om = x_w + (c(self.d0[:, 1], t) * e2 + c(self.g[:, 1], t) * d).real
        th = x_w * t + (c(self.wd0, t) * (e2 - 1.0) + c(self.wg, t) * d).real
        return i, om, th

    def didt(self, t):
        """``di/dt`` (A/s) at ``t``."""
        i, om, _ = self.state(t)
        c, a = self._col, self.a
        return c(a[:, 0, 0], t) * i + c(a[:, 0, 1], t) * om + c(self.b2[:, 0], t)

    def on_grid(self, grid):
        """``(θ, di/dt)`` on the shared ``grid`` (shape (N, K)) for bracketing."""
        tg = np.broadcast_to(grid, (self.l1.size, grid.size))
        i, om, th = self.state(tg)
        a = self.a
        return th, a[:, 0, 0, None] * i + a[:, 0, 1, None] * om + self.b2[:, 0, None]

    def cross_theta(self, level, grid, th_grid):
        """First time θ reaches ``level`` (rad); NaN beyond the grid."""
        return refine_first_zero(lambda t: self.state(t)[2] - level, lambda t: self.state(t)[1],
                                 th_grid - level[:, None] >= 0, grid)

    def peak_time(self, grid, didt_grid):
        """First time di/dt falls to zero (the running current's peak); NaN if none."""
        return refine_first_zero(lambda t: -self.didt(t), None, -didt_grid >= 0, grid)

    # ------------------------------------------------------------------ fast closed forms
    def _theta_omega(self, idx, t):
        """θ (rad) and ω (rad/s) of the variants ``idx`` at their times ``t`` (real modes)."""
        e2, d = _e2_d(self.l1[idx], self.l2[idx], self.delta[idx], t)
        x_w = self.x_inf[idx, 1]
        th = x_w * t + self.wd0[idx] * (e2 - 1.0) + self.wg[idx] * d
        om = x_w + self.d0[idx, 1] * e2 + self.g[idx, 1] * d
        return th, om

    def cross_theta_fast(self, level, horizon: float):
        """First time (s) θ reaches ``level`` (rad, per variant), by Newton's method from the
        asymptote on the unconverged variants only; NaN if the motor does not run forward
        or the crossing comes after ``horizon`` (s). Requires :attr:`fast`."""
        level = np.broadcast_to(level, self.l1.shape)
        x_w = self.x_inf[:, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (level + self.wd0) / x_w
        ok = (x_w > 0) & np.isfinite(t)
        t = np.where(ok, np.maximum(t, GRID_T_MIN_S), np.nan)
        lo = np.zeros_like(t)
        hi = np.full_like(t, np.inf)
        idx = np.flatnonzero(ok)
        for _ in range(MAX_ITER):
            if idx.size == 0:
                break
            ti = t[idx]
            th, om = self._theta_omega(idx, ti)
            f = th - level[idx]
            below = f < 0
            lo_i = np.where(below, ti, lo[idx])
            hi_i = np.where(below, hi[idx], ti)
            with np.errstate(divide="ignore", invalid="ignore"):
                tn = ti - f / om
            inside = (tn > lo_i) & (tn < hi_i)
            tn = np.where(inside, tn, np.where(np.isfinite(hi_i), 0.5 * (lo_i + hi_i),
                                               2.0 * ti))
            small_f = np.abs(f) <= 4.0 * _EPS * np.maximum(np.abs(th), level[idx])
            small_step = inside & (np.abs(tn - ti) <= 4.0 * _EPS * ti)
            collapsed = hi_i - lo_i <= 2.0 * _EPS * hi_i
            done = small_f | small_step | collapsed
            # A residual at rounding level keeps its point, a converged Newton step its
            # iterate, a collapsed bracket its upper end (like the grid refinement).
            t[idx] = np.where(small_f, ti, np.where(small_step | ~collapsed, tn, hi_i))
            lo[idx], hi[idx] = lo_i, hi_i
            idx = idx[~done]
        return np.where(t <= horizon, t, np.nan)

    def peak_time_fast(self, horizon: float):
        """Time (s) the running current peaks, ``di/dt = 0``, in closed form: with
        ``i = x + α e^{λ₁t} + β e^{λ₂t}`` the root of ``αλ₁e^{λ₁t} + βλ₂e^{λ₂t}``;
        NaN if there is none before ``horizon`` (s). Requires :attr:`fast`."""
        al, be = self._i_coefficients()
        with np.errstate(divide="ignore", invalid="ignore"):
            r = -(be * self.l2) / (al * self.l1)
            t = np.log(r) / self.delta
        return np.where((r > 1.0) & (t <= horizon), t, np.nan)

    def _i_coefficients(self):
        """``α, β`` (A) of ``i(t) = x_i + α e^{λ₁t} + β e^{λ₂t}`` (real modes)."""
        al = self.g[:, 0] / self.delta
        return al, self.d0[:, 0] - al

    def sq_integral_fast(self, t):
        """``∫₀ᵗ i² ds`` (A²·s) per variant, exactly: ``i²`` is a sum of six exponentials.
        Requires :attr:`fast`."""
        x = self.x_inf[:, 0]
        al, be = self._i_coefficients()
        l1, l2 = self.l1, self.l2

        def ex(lam):
            return np.expm1(lam * t) / lam  # ∫₀ᵗ e^{λs} ds (λ < 0: stable modes)

        return (x * x * t + 2.0 * x * (al * ex(l1) + be * ex(l2)) + al * al * ex(2.0 * l1)
                + 2.0 * al * be * ex(l1 + l2) + be * be * ex(2.0 * l2))


def refine_first_zero(f, fprime, above, grid):
    """First upward zero of ``f`` per variant from its sign on ``grid`` (``above``: f ≥ 0),
    refined to double precision by Newton steps (if ``fprime``) kept inside the bracket."""
    has = above.any(axis=1)
    k = np.argmax(above, axis=1)
    hi = grid[k]
    lo = np.where(k > 0, grid[np.maximum(k - 1, 0)], 0.0)
    t = 0.5 * (lo + hi)
    for _ in range(MAX_ITER):
        v = f(t)
        lo = np.where(v < 0, t, lo)
        hi = np.where(v >= 0, t, hi)
        if fprime is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                tn = t - v / fprime(t)
            tn = np.where((tn > lo) & (tn < hi), tn, 0.5 * (lo + hi))
        else:
            tn = 0.5 * (lo + hi)
        done = (np.abs(tn - t) <= 2.0 * _EPS * t) | (hi - lo <= 2.0 * _EPS * hi) | ~has
        t = tn
        if np.all(done):
            break
    return np.where(has, t, np.nan)
