"""The grid-free crossing search of :mod:`reflexsim.linear` against dense sampling.

The reference samples the trajectory with the augmented matrix exponential (scipy's ``expm``,
independent of the modal form the search uses) on a dense uniform grid, brackets the first
upward sign change and refines it with ``brentq``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.optimize import brentq

from reflexsim.linear import exp_sum_roots, first_upward_crossing, flow, illinois

#: Dense reference grid: 20,001 points over the window. Two sign changes closer than one
#: grid step would be missed by the reference; such draws are skipped (see _reference).
GRID_POINTS = 20_001
#: Crossing times agree to this (s): the search refines to 1e-15 + 4 ε t, brentq to 1e-14.
TIME_TOL_S = 1e-12


def _traj(a, b, x0):
    n = len(b)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a, b

    def x(t: float) -> np.ndarray:
        return (expm(m * t) @ np.append(x0, 1.0))[:n]

    return x


def _reference(a, b, x0, c, level, direction, t_to):
    x = _traj(a, b, x0)
    n = len(b)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a, b
    ts = np.linspace(0.0, t_to, GRID_POINTS)
    step = expm(m * ts[1])
    xs = np.empty((ts.size, n + 1))
    xs[0] = np.append(x0, 1.0)
    for k in range(1, ts.size):
        xs[k] = step @ xs[k - 1]
    s = direction * (xs[:, :n] @ c - level)
    hits = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    if hits.size == 0:
        return math.inf
    j = int(hits[0])
    return brentq(lambda t: direction * (x(t) @ c - level), ts[j], ts[j + 1], xtol=1e-14)


def _random_system(rates, integrator: bool, seed: int):
    """A flow with the given real rates (and an integrator, as the motor's position) in a
    random basis, a start, a functional and a window of five slow time constants."""
    rng = np.random.default_rng(seed)
    n = len(rates) + (1 if integrator else 0)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    d = np.array(list(rates) + ([0.0] if integrator else []))
    a = q @ np.diag(d) @ np.linalg.inv(q)
    b = rng.normal(size=n)
    return a, b, rng.normal(size=n), rng.normal(size=n), 5.0 / min(abs(r) for r in rates)


@given(st.lists(st.floats(-2000.0, -0.5), min_size=2, max_size=3, unique=True),
       st.booleans(), st.floats(-1.0, 1.0), st.sampled_from([1, -1]),
       st.integers(0, 2**31 - 1))
@settings(max_examples=60, deadline=None, derandomize=True)
def test_first_crossing_matches_dense_sampling(rates, integrator, level, direction, seed):
    """Real modes (with or without an integrator, as the motor's position) over a window of
    several slow time constants: the first crossing equals the dense reference's."""
    a, b, x0, c, t_to = _random_system(rates, integrator, seed)
    fl = flow(a, b)
    t, k = fl.first_crossing(x0, [(c, level, direction)], 0.0, t_to)
    ref = _reference(a, b, x0, c, level, direction, t_to)
    if math.isinf(ref):
        if k >= 0:  # a near-tangency the grid cannot resolve: it must be genuine, on the far
            # side of the level at t
            assert direction * (fl.at1(x0, t) @ c - level) >= -1e-12
        return
    assert k == 0
    assert abs(t - ref) <= TIME_TOL_S + 1e-9 * ref
    # The time returned is on the crossed side (the engine snaps onto the level from there).
    assert direction * (fl.at1(x0, t) @ c - level) >= -1e-12


def test_two_crossings_in_one_window_the_first_is_found():
    """A sum of two exponentials that rises above the level and falls back: an upward search
    finds the rise, a downward one the fall, each where the closed form puts it."""
    # g(t) = e^{-t} - e^{-3t}: maximum 0.3849 at t = ln(3)/2; level 0.2.
    terms = [(1.0, -1.0), (-1.0, -3.0)]
    up = first_upward_crossing(terms, -0.2, 0.0, 0.0, 10.0)
    down = first_upward_crossing([(-a, mu) for a, mu in terms], 0.2, 0.0, 0.0, 10.0)
    g = lambda t: math.exp(-t) - math.exp(-3 * t) - 0.2  # noqa: E731
    assert up < math.log(3) / 2 < down
    assert abs(g(up)) < 1e-14 and abs(g(down)) < 1e-14
    assert exp_sum_roots(terms, -0.2, 0.0, 0.0, 10.0) == pytest.approx([up, down], abs=1e-14)


def test_ramp_and_no_crossing():
    """A ramp plus a decaying mode (the motor's position); a level it never reaches."""
    t = first_upward_crossing([(-1.0, -50.0)], 1.0 - 2.0, 1.0, 0.0, 100.0)
    assert abs(-math.exp(-50 * t) + 1.0 - 2.0 + t) < 1e-14
    assert first_upward_crossing([(-1.0, -50.0)], -2.0, 0.0, 0.0, 100.0) == math.inf


def test_illinois_brackets_and_returns_the_crossed_side():
    root = illinois(lambda t: t**3 - 2.0, 0.0, -2.0, 2.0, 6.0)
    assert root**3 - 2.0 >= 0.0
    assert abs(root - 2.0 ** (1 / 3)) <= 1e-15 + 4 * np.finfo(float).eps * root


@given(st.floats(-100.0, -0.01), st.floats(-10.0, 10.0), st.floats(-10.0, 10.0),
       st.lists(st.floats(0.0, 50.0), min_size=1, max_size=8))
@settings(max_examples=50, deadline=None, derandomize=True)
def test_scalar_plain_math_matches_numpy(a, b, x0, taus):
    """The plain-``math`` single-time path and the numpy path of :meth:`AffineFlow.at`: the
    same closed form ``(x0 + b/a) e^{a t} - b/a``, so equal up to the rounding of its terms
    (a few ulps of ``|x0| + |b/a|``, which cancel at small ``t``)."""
    fl = flow([[a]], [b])
    via_list = fl.at([x0], list(taus))
    via_array = fl.at(np.array([x0]), np.array(taus))
    scale = abs(x0) + abs(b / a)
    np.testing.assert_allclose(via_list, via_array, rtol=1e-14,
                               atol=8 * np.finfo(float).eps * scale)


def _slope_bound(a, b, x0, c, level, direction):
    """The previous quiet bound, one Newton step from 0 on ``g(0) + |p1| t + Σ |a_j| (1 -
    e^{μ_j t})`` (every modal term counted against), from numpy's eigen-decomposition:
    ``-g(0) / (|p1| + Σ |a_j μ_j|)``."""
    lam, v = np.linalg.eig(a)
    lam, v = lam.real, v.real
    z0 = np.linalg.solve(v, x0)
    beta = np.linalg.solve(v, b)
    w = c @ v
    g0 = direction * (c @ x0 - level)
    zero = np.abs(lam) <= 1e-9
    u = np.where(zero, 0.0, z0 + beta / np.where(zero, 1.0, lam))
    ramp = abs(float(np.sum(w * beta * zero)))
    return -g0 / (ramp + float(np.sum(np.abs(w * u * lam))))


@given(st.lists(st.floats(-2000.0, -0.5), min_size=2, max_size=3, unique=True),
       st.booleans(), st.floats(-1.0, 1.0), st.sampled_from([1, -1]),
       st.floats(0.0, 1.0), st.sampled_from([0.0, 1e-3, 0.1, 1.0, math.inf]),
       st.integers(0, 2**31 - 1))
@settings(max_examples=60, deadline=None, derandomize=True)
def test_quiet_time_never_passes_a_crossing(rates, integrator, level, direction, extra,
                                            horizon, seed):
    """The time before which ``quiet_for`` says no threshold can be crossed is never later
    than the first crossing the dense reference finds of any of them (two levels on one
    functional, of which only the nearer is bounded, and whatever horizon it is refined
    to); it is positive whenever the functional starts clearly below its level, and never
    shorter than the slope bound it replaced (up to the horizon)."""
    a, b, x0, c, t_to = _random_system(rates, integrator, seed)
    fl = flow(a, b)
    far = level + direction * extra  # beyond the first level: crossed after it, if at all
    specs = [(tuple(c), far, direction), (tuple(c), level, direction)]
    quiet = fl.quiet_for(x0, specs, horizon * t_to)
    assert quiet >= 0.0
    assert quiet == fl.quiet_for(x0, list(specs), horizon * t_to)  # memo of the prepared list
    # Started below the near level, the functional crosses it before the far one (the
    # first crossing of both); started at or above it, nothing is quiet.
    if direction * (x0 @ c - level) >= 0.0:
        assert quiet == 0.0
        return
    ref = _reference(a, b, x0, c, level, direction, t_to)
    if math.isfinite(ref):
        assert quiet <= ref
    # Tighter than nothing whenever the state starts clearly below its level.
    if direction * (x0 @ c - level) < -1e-3:
        assert quiet > 0.0
        old = _slope_bound(a, b, x0, c, level, direction)
        assert quiet >= min(old * (1.0 - 1e-9), horizon * t_to)
