"""The windowed flow's integration cache and its restart inside the window."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim import nonlinear
from reflexsim.linear import flow
from reflexsim.nonlinear import SHIFT_ATOL_V, WindowedFlow

#: The window is integrated with rtol = atol = 1e-7 (nonlinear.RTOL, ATOL_V); against the
#: closed form of a linear test equation the error stays within a few times that.
INTEGRATION_TOL_V = 1e-6


def _make_rhs(rate: float, target: float):
    def rhs(t: float, v: float) -> float:
        return -rate * (v - target)

    return rhs


@given(st.floats(1.0, 1e4), st.floats(-5.0, 5.0), st.floats(-5.0, 5.0))
@settings(max_examples=25, deadline=None)
def test_cache_serves_the_same_trajectory_and_only_the_same(rate, target, x0):
    nonlinear.clear_cache()
    tail = flow([[-rate]], [rate * target])
    w = 3.0 / rate
    first = WindowedFlow(_make_rhs(rate, target), x0, w, tail)
    again = WindowedFlow(_make_rhs(rate, target), x0, w, tail)  # a new closure, same values
    other = WindowedFlow(_make_rhs(rate, target + 0.5), x0, w, tail)
    assert nonlinear.cache_stats() == {"hits": 1, "misses": 2, "size": 2}
    ts = np.linspace(0.0, w, 7)
    exact = target + (x0 - target) * np.exp(-rate * ts)
    np.testing.assert_allclose(first.at([x0], ts)[:, 0], exact, atol=INTEGRATION_TOL_V)
    np.testing.assert_array_equal(again.at([x0], ts), first.at([x0], ts))
    np.testing.assert_allclose(other.at([x0], ts)[:, 0], exact + 0.5 * (1 - np.exp(-rate * ts)),
                               atol=INTEGRATION_TOL_V)


def test_mutable_closures_are_never_cached():
    nonlinear.clear_cache()
    state = {"target": 1.0}

    def rhs(t: float, v: float) -> float:
        return -(v - state["target"])

    tail = flow([[-1.0]], [1.0])
    a = WindowedFlow(rhs, 0.0, 1.0, tail)
    state["target"] = 2.0
    b = WindowedFlow(rhs, 0.0, 1.0, tail)
    assert nonlinear.cache_stats()["hits"] == 0
    assert b.at([0.0], [1.0])[0, 0] == pytest.approx(2 * a.at([0.0], [1.0])[0, 0], rel=1e-5)


def test_restart_inside_the_window_accepts_the_snapped_level():
    """The engine snaps a crossed state onto the level; the restarted flow accepts it within
    SHIFT_ATOL_V and rejects anything further off."""
    nonlinear.clear_cache()
    rate, target = 1e8, 0.0  # a drain falling from 5 V in tens of ns
    tail = flow([[-rate]], [0.0])
    wf = WindowedFlow(_make_rhs(rate, target), 5.0, 1e-7, tail)
    t, k = wf.first_crossing([5.0], [((1.0,), 0.75, -1)], 0.0, 1e-6)
    assert k == 0 and t == pytest.approx(math.log(5.0 / 0.75) / rate, rel=1e-6)
    moved = wf.shifted(t)
    assert moved.starts_at(0.75 + 0.5 * SHIFT_ATOL_V)
    assert not moved.starts_at(0.75 + 3 * SHIFT_ATOL_V)
    np.testing.assert_allclose(moved.at([0.75], [1e-8])[0, 0], wf.at([5.0], [t + 1e-8])[0, 0],
                               rtol=1e-12)
