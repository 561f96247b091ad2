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
           "MAX_ITER", "SEPARATION_MIN", "PiecewiseMotion", "MAX_ARCS", "first_order_cross",
           "first_order_sq_integral", "sq_integral_gl", "GL_NODES", "GL_INTERVALS"]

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
#: Composite Gauss–Legendre rule for the running-phase ∫i² dt where the modes are complex or
#: nearly equal (else it is exact in closed form): nodes per sub-interval and geometric
#: sub-intervals of [0, T] (the first one [0, 1e-7·T]).
GL_NODES, GL_INTERVALS = 8, 22
_GL_X, _GL_W = np.polynomial.legendre.leggauss(GL_NODES)
_GL_EDGES = np.concatenate(([0.0], np.geomspace(1e-7, 1.0, GL_INTERVALS)))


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


def sq_integral_gl(run: Running, t):
    """``∫₀ᵗ i² ds`` (A²·s) per variant of ``run`` by the composite Gauss–Legendre rule
    (:data:`GL_NODES` nodes on each of :data:`GL_INTERVALS` geometric sub-intervals), for
    modes where :meth:`Running.sq_integral_fast` does not apply."""
    lo_e, hi_e = _GL_EDGES[:-1], _GL_EDGES[1:]
    u = (0.5 * (hi_e - lo_e)[:, None] * (_GL_X[None, :] + 1.0) + lo_e[:, None]).ravel()
    wu = (0.5 * (hi_e - lo_e)[:, None] * _GL_W[None, :]).ravel()
    i_q = run.state(t[:, None] * u[None, :])[0]
    return t * (i_q**2 @ wu)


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


def first_order_cross(y0, y_inf, tau, level):
    """Time for ``y = y∞ + (y₀ − y∞) e^{−t/τ}`` to reach ``level`` (NaN if never)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (level - y_inf) / (y0 - y_inf)
        t = -tau * np.log(r)
    return np.where((r > 0) & (r <= 1) & np.isfinite(t), t, np.nan)


def first_order_sq_integral(i_end, i0, tau, t):
    """∫₀ᵗ (i_end + (i0 − i_end) e^{−s/τ})² ds, element-wise."""
    c = i0 - i_end
    return (i_end**2 * t - 2.0 * i_end * c * tau * np.expm1(-t / tau)
            - 0.5 * c * c * tau * np.expm1(-2.0 * t / tau))


# ------------------------------------------------------------------ piecewise source (L298)
#: Arcs a variant's reflex motion passes through at most (held, running or at the open stop,
#: each on one piece of the bridge's source): held → running → stopped on either side of the
#: knee is at most six; a variant still moving on after this many is unresolved (NaN).
MAX_ARCS = 16
HELD, RUNNING, STOPPED = 0, 1, 2


def _monotone_root(f, df, lo, hi, t, todo):
    """Root of ``f`` (increasing on each variant's bracket ``[lo, hi]``, ``f(lo) ≤ 0 <
    f(hi)``; ``hi`` may be infinite) from the start ``t``, by Newton steps kept inside the
    bracket (bisection, or doubling while the bracket is open), for the variants ``todo``
    (the others keep ``t``)."""
    done = ~todo
    for _ in range(MAX_ITER):
        if np.all(done):
            break
        v = f(t)
        lo = np.where(v < 0, t, lo)
        hi = np.where(v >= 0, t, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = t - v / df(t)
        inside = (tn > lo) & (tn < hi)
        tn = np.where(inside, tn, np.where(np.isfinite(hi), 0.5 * (lo + hi), 2.0 * t))
        # a Newton step at rounding level keeps its iterate, a collapsed bracket its top
        step = inside & (np.abs(tn - t) <= 4.0 * _EPS * t)
        collapsed = np.isfinite(hi) & (hi - lo <= 2.0 * _EPS * hi)
        t = np.where(done | (v == 0), t, np.where(collapsed & ~step, hi, tn))
        done = done | step | collapsed | (v == 0)
    return t


class PiecewiseMotion:
    """The reflex motion on a bridge source of two affine pieces of the current, joined at
    the knee ``i_k`` (the L298's floor below it, its affine law above,
    :func:`reflexsim.blocks.hbridge.drive_segments`), per variant and exactly: a crossing of
    the knee is a mode change, found to double precision, after which the motion continues
    from that state on the other piece (as the engine's ``motor.source_piece_*`` guards do).

    Each variant passes through arcs of one mechanical mode on one piece: held (ω = 0, the
    current first order until it reaches the break-away current ``i_b``), running (``[i,
    ω]`` 2×2 affine, :class:`Running`, until θ reaches the open stop) and stopped at the open
    stop (first order again). On a running arc of real, separated modes the current has at
    most one extremum (:meth:`Running.peak_time_fast`), so its knee crossing is bracketed
    exactly on the monotone part before or after it; otherwise the shared geometric grid
    brackets it (as for θ). The speed is assumed to stay positive while running (a piece on
    which the motor cannot keep running, ``ω∞ ≤ 0``, marks the variant ``stalled``).

    Parameters
    ----------
    n : int
        Variants.
    knee : array_like
        Knee current (A, per variant; ``≤ 0`` starts on the upper piece).
    lower, upper : tuple of array_like
        ``(v_src, r_series)`` (V, Ω) of the pieces below and above the knee.
    r_w, l_h, k, inertia, b_visc, coulomb, i_b : array_like
        Winding (Ω, H), motor constant (V·s/rad), shaft inertia (kg·m²), viscous friction
        (N·m·s), Coulomb friction (N·m) and break-away current (A).
    theta_rel, theta_open : array_like
        Shaft angles (rad) of the release and of the open stop.
    horizon : float
        Latest time (s) a crossing is looked for.

    Attributes
    ----------
    t_break, t_release, t_open : numpy.ndarray
        Break-away, release and open-stop times (s after the drive; NaN if none).
    runs : numpy.ndarray
        The motor breaks away and keeps running (bool).
    """

    def __init__(self, n, knee, lower, upper, r_w, l_h, k, inertia, b_visc, coulomb, i_b,
                 theta_rel, theta_open, horizon) -> None:
        def bc(x):
            return np.array(np.broadcast_to(np.asarray(x, dtype=float), (n,)))

        self.n, self.horizon = n, float(horizon)
        self.knee = bc(knee)
        self.v = np.stack([bc(lower[0]), bc(upper[0])])
        self.r = np.stack([bc(lower[1]), bc(upper[1])])
        (self.r_w, self.l_h, self.k, self.inertia, self.b_visc, self.coulomb, self.i_b,
         self.theta_rel, self.theta_open) = (bc(x) for x in (
            r_w, l_h, k, inertia, b_visc, coulomb, i_b, theta_rel, theta_open))
        n_pts = int(GRID_POINTS_PER_DECADE * np.log10(self.horizon / GRID_T_MIN_S)) + 2
        self.grid = np.geomspace(GRID_T_MIN_S, self.horizon, n_pts)
        self.t_break, self.t_release, self.t_open = (np.full(n, np.nan) for _ in range(3))
        self.stalled = np.zeros(n, dtype=bool)
        #: One entry per arc: (kind, variants, start (s), duration (s), its closed form).
        self.arcs: list[tuple] = []
        # the drive starts at rest, the current zero, on the piece holding zero
        self.t0, self.i0, self.w0, self.th0 = (np.zeros(n) for _ in range(4))
        self.mech = np.zeros(n, dtype=int)
        self.piece = np.where(self.knee > 0.0, 0, 1)
        active = np.ones(n, dtype=bool)
        for _ in range(MAX_ARCS):
            act = np.flatnonzero(active)
            if act.size == 0:
                break
            fo = act[self.mech[act] != RUNNING]
            rn = act[self.mech[act] == RUNNING]
            if fo.size:
                active[fo] = self._first_order_arcs(fo)
            if rn.size:
                active[rn] = self._running_arcs(rn)
        unresolved = active
        self.t_release[unresolved] = np.nan
        self.t_open[unresolved] = np.nan
        self.stalled |= unresolved
        self.runs = np.isfinite(self.t_break) & ~self.stalled

    def _source(self, idx):
        p = self.piece[idx]
        return self.v[p, idx], self.r[p, idx]

    def _first_order_arcs(self, idx):
        """Held or stopped (ω = 0): the current first order on its piece, to the knee (the
        current heading there) or, held, to the break-away current. Returns which variants
        go on."""
        v, r = self._source(idx)
        rt = self.r_w[idx] + r
        i_inf, tau = v / rt, self.l_h[idx] / rt
        i0, kn, low = self.i0[idx], self.knee[idx], self.piece[idx] == 0
        heading = np.where(low, i_inf > kn, i_inf < kn)
        t_knee = np.where(heading, first_order_cross(i0, i_inf, tau, kn), np.nan)
        held = self.mech[idx] == HELD
        ib = self.i_b[idx]
        t_b = np.where(held & (i0 >= ib), 0.0,
                       np.where(held & (i_inf > ib), first_order_cross(i0, i_inf, tau, ib),
                                np.nan))
        knee_first = np.isfinite(t_knee) & ~(t_b < t_knee)
        brk = np.isfinite(t_b) & ~knee_first
        dur = np.where(knee_first, t_knee, np.where(brk, t_b, np.inf))
        self.arcs.append((HELD, idx, self.t0[idx].copy(), dur, (i0.copy(), i_inf, tau)))
        t_end = self.t0[idx] + np.where(np.isfinite(dur), dur, 0.0)
        self.t0[idx] = t_end
        self.piece[idx] = np.where(knee_first, 1 - self.piece[idx], self.piece[idx])
        self.i0[idx] = np.where(knee_first, kn, np.where(brk, ib, i0))
        self.mech[idx] = np.where(brk, RUNNING, self.mech[idx])
        self.t_break[idx] = np.where(brk, t_end, self.t_break[idx])
        return knee_first | brk

    def _running_arcs(self, idx):
        """Running: ``[i, ω]`` on its piece until the knee or the open stop (the release
        noted on the way). Returns which variants go on."""
        m = idx.size
        v, r = self._source(idx)
        l_h, jt = self.l_h[idx], self.inertia[idx]
        a = np.zeros((m, 2, 2))
        a[:, 0, 0] = -(self.r_w[idx] + r) / l_h
        a[:, 0, 1] = -self.k[idx] / l_h
        a[:, 1, 0] = self.k[idx] / jt
        a[:, 1, 1] = -self.b_visc[idx] / jt
        b2 = np.stack([v / l_h, -self.coulomb[idx] / jt], axis=1)
        run = Running(a, b2, np.stack([self.i0[idx], self.w0[idx]], axis=1))
        forward = run.x_inf[:, 1] > 0
        th0 = self.th0[idx]
        lv_open = self.theta_open[idx] - th0
        to_release = np.isnan(self.t_release[idx]) & (th0 < self.theta_rel[idx])
        lv_rel = np.where(to_release, self.theta_rel[idx] - th0, 1.0)
        kn, low = self.knee[idx], self.piece[idx] == 0
        if run.fast:
            t_open = run.cross_theta_fast(lv_open, self.horizon)
            t_rel = run.cross_theta_fast(lv_rel, self.horizon)
            t_knee = self._knee_fast(run, kn, np.where(low, 1.0, -1.0))
            t_pk = run.peak_time_fast(self.horizon)
        else:
            th_grid, didt_grid = run.on_grid(self.grid)
            t_open = run.cross_theta(lv_open, self.grid, th_grid)
            t_rel = run.cross_theta(lv_rel, self.grid, th_grid)
            s = np.where(low, 1.0, -1.0)
            i_grid = run.state(np.broadcast_to(self.grid, (m, self.grid.size)))[0]
            t_knee = refine_first_zero(lambda t: s * (run.state(t)[0] - kn),
                                       lambda t: s * run.didt(t),
                                       s[:, None] * (i_grid - kn[:, None]) >= 0, self.grid)
            t_pk = run.peak_time(self.grid, didt_grid)
        t_open = np.where(forward, t_open, np.nan)
        t_knee = np.where(t_knee <= self.horizon, t_knee, np.nan)
        stop_first = np.isfinite(t_open) & ~(t_knee < t_open)
        knee_first = np.isfinite(t_knee) & ~stop_first
        dur = np.where(stop_first, t_open, np.where(knee_first, t_knee, np.inf))
        released = to_release & forward & (t_rel <= dur)
        t0 = self.t0[idx].copy()
        self.t_release[idx] = np.where(released, t0 + t_rel, self.t_release[idx])
        self.arcs.append((RUNNING, idx, t0, dur, (run, t_pk)))
        te = np.where(np.isfinite(dur), dur, 0.0)
        i_e, w_e, th_e = run.state(te)
        self.t0[idx] = t0 + te
        self.t_open[idx] = np.where(stop_first, t0 + te, self.t_open[idx])
        self.piece[idx] = np.where(knee_first, 1 - self.piece[idx], self.piece[idx])
        self.i0[idx] = np.where(knee_first, kn, i_e)
        self.w0[idx] = np.where(knee_first, w_e, 0.0)
        self.th0[idx] = np.where(stop_first, self.theta_open[idx], th0 + th_e)
        self.mech[idx] = np.where(stop_first, STOPPED, RUNNING)
        self.stalled[idx] |= ~forward
        return (stop_first | knee_first) & forward

    @staticmethod
    def _knee_fast(run, level, s):
        """First time the running current crosses ``level`` (A) in the direction ``s``
        (+1 up, -1 down) from the side it starts on, for real, separated modes: the current
        ``x + α e^{λ₁t} + β e^{λ₂t}`` has at most one extremum ``t_e``, so the crossing is on
        the monotone ``(0, t_e]`` or ``[t_e, ∞)``; NaN if none."""
        x = run.x_inf[:, 0]
        t_e = run.peak_time_fast(np.inf)
        has_e = np.isfinite(t_e)
        i_e = run.state(np.where(has_e, t_e, 0.0))[0]
        f_end_a = s * (np.where(has_e, i_e, x) - level)
        in_a = f_end_a > 0
        in_b = ~in_a & has_e & (s * (x - level) > 0)
        lo = np.where(in_b, t_e, 0.0)
        hi = np.where(in_a & has_e, t_e, np.inf)
        scale = 1.0 / np.abs(run.l1)
        t_start = np.where(np.isfinite(hi), 0.5 * (lo + hi), lo + scale)
        t = _monotone_root(lambda t: s * (run.state(t)[0] - level),
                           lambda t: s * run.didt(t), lo, hi, t_start, in_a | in_b)
        return np.where(in_a | in_b, t, np.nan)

    # ------------------------------------------------------------------ stress
    @staticmethod
    def _current(kind, data, t):
        """Current (A) of an arc at its local times ``t`` (s; ``inf``: its asymptote)."""
        if kind != RUNNING:
            i0, i_inf, tau = data
            return i_inf + (i0 - i_inf) * np.exp(-t / tau)
        run = data[0]
        fin = np.isfinite(t)
        return np.where(fin, run.state(np.where(fin, t, 0.0))[0], run.x_inf[:, 0])

    def _peak(self, kind, data, t):
        """Largest current (A) of an arc over its local ``[0, t]``: at an end, or at the
        running current's extremum inside."""
        pk = np.maximum(self._current(kind, data, np.zeros_like(t)),
                        self._current(kind, data, t))
        if kind == RUNNING:
            t_pk = data[1]
            inside = np.isfinite(t_pk) & (t_pk < t)
            pk = np.where(inside, np.maximum(pk, self._current(kind, data,
                                                              np.where(inside, t_pk, 0.0))),
                          pk)
        return pk

    @staticmethod
    def _sq_integral(kind, data, t):
        """``∫₀ᵗ i² ds`` (A²·s) of an arc over its local ``[0, t]``."""
        if kind != RUNNING:
            i0, i_inf, tau = data
            return first_order_sq_integral(i_inf, i0, tau, t)
        run = data[0]
        fin = np.isfinite(t)
        tf = np.where(fin, t, 0.0)
        e = run.sq_integral_fast(tf) if run.fast else sq_integral_gl(run, tf)
        return np.where(fin, e, np.inf)

    def stress(self, t_od):
        """Peak current while running (A), peak current and ``∫i² dt`` (A²·s) over the
        overdrive ``[0, t_od]`` (s after the drive, per variant)."""
        t_od = np.broadcast_to(np.asarray(t_od, dtype=float), (self.n,))
        pk_run = np.full(self.n, -np.inf)
        pk_od = np.full(self.n, -np.inf)
        sq = np.zeros(self.n)
        for kind, idx, t0, dur, data in self.arcs:
            inside = t_od[idx] > t0
            e = np.where(inside, np.minimum(t_od[idx] - t0, dur), 0.0)
            pk_od[idx] = np.where(inside | (t0 == 0.0),
                                  np.maximum(pk_od[idx], self._peak(kind, data, e)),
                                  pk_od[idx])
            sq[idx] += np.where(inside, self._sq_integral(kind, data, e), 0.0)
            if kind == RUNNING:
                pk_run[idx] = np.maximum(pk_run[idx], self._peak(kind, data, dur))
        return pk_run, pk_od, sq
