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

#: The window is integrated with rtol = atol = 1e-5 (nonlinear.RTOL, ATOL_V); against the
#: closed form of a linear test equation the error stays within ten times that.
INTEGRATION_TOL_V = 1e-4


def _make_rhs(rate: float, target: float):
    def rhs(t: float, v: float) -> float:
        return -rate * (v - target)

    return rhs


@given(st.floats(1.0, 1e4), st.floats(-5.0, 5.0), st.floats(-5.0, 5.0))
@settings(max_examples=25, deadline=None, derandomize=True)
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


def test_another_integrator_is_used_until_restored():
    """set_integrator: the windows are integrated by the given function (here the built-in
    one, counted), the cache is emptied on each swap, and the call hands back the previous."""
    calls = []

    def counted(rhs, x0, window_s):
        calls.append((x0, window_s))
        return nonlinear.rodas_integrate(rhs, x0, window_s)

    tail = flow([[-10.0]], [10.0])
    WindowedFlow(_make_rhs(10.0, 1.0), 0.0, 0.3, tail)  # cached by the built-in integrator
    previous = nonlinear.set_integrator(counted)
    try:
        assert previous is nonlinear.rodas_integrate
        assert nonlinear.cache_stats()["size"] == 0
        a = WindowedFlow(_make_rhs(10.0, 1.0), 0.0, 0.3, tail)
        WindowedFlow(_make_rhs(10.0, 1.0), 0.0, 0.3, tail)  # served from the cache
        assert calls == [(0.0, 0.3)]
    finally:
        assert nonlinear.set_integrator(previous) is counted
    b = WindowedFlow(_make_rhs(10.0, 1.0), 0.0, 0.3, tail)
    assert len(calls) == 1 and nonlinear.cache_stats() == {"hits": 0, "misses": 1, "size": 1}
    np.testing.assert_array_equal(a.at([0.0], [0.1, 0.3]), b.at([0.0], [0.1, 0.3]))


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


#: Bounds the window's tolerances (nonlinear.RTOL, ATOL_V = 1e-5) are chosen to meet, against
#: a 1e-12 integration of the same equation (solver verification: same ODE, same method):
#: the drain within 0.5 mV on its 5 V swing, so each crossing of the bridge's input thresholds
#: within 0.5 mV / |dv/dt| there; at the defaults within 0.1 ps (a ten-millionth of the
#: bridge's own 1 µs propagation delay). Measured (reflexsim.rosenbrock): 1.2e-5 V and
#: 1.4e-14 s at the defaults, 5.3e-5 V at the worst of 16 draws (scipy's LSODA, used before:
#: 6.5e-5 V and 4e-14 s, 1.0e-4 V).
TURN_ON_V_TOL, TURN_ON_T_TOL_S = 5e-4, 1e-13


def test_turn_on_window_at_the_defaults():
    from reflexsim.params import BoardParams

    f = BoardParams().fet
    worst = _check_turn_on(f.vgs_th_v, f.pullup_ohm, f.load_c_f)
    assert worst <= TURN_ON_T_TOL_S


@given(st.floats(0.8, 3.0), st.floats(1e3, 100e3), st.floats(20e-12, 1e-9))
@settings(max_examples=10, deadline=None, derandomize=True)
def test_turn_on_window_meets_its_error_bounds(vgs_th, pullup, load_c):
    _check_turn_on(vgs_th, pullup, load_c)


def _check_turn_on(vgs_th: float, pullup: float, load_c: float) -> float:
    """The board's FET turn-on (level-1 drain under the 555's closed-form gate edge), over
    the FET's parameter range, against a tight reference run."""
    from dataclasses import replace

    from scipy.integrate import solve_ivp

    from reflexsim.blocks import fet_inverter as fet
    from reflexsim.blocks import timer555 as t555
    from reflexsim.params import BoardParams

    b = BoardParams()
    p = replace(b.fet, vgs_th_v=vgs_th, pullup_ohm=pullup, load_c_f=load_c)
    hi, tau = t555.output_level_v(True, b.timer555), t555.output_tau_s(True, b.timer555)
    vdd = b.supply.logic_v

    def rhs(t: float, v: float) -> float:
        return fet.drain_dvdt(float(v), hi + (vgs_th - hi) * math.exp(-t / tau), vdd, p)

    w = 10.0 * tau
    ta, tb = fet.drain_flow(hi, vdd, p)
    nonlinear.clear_cache()
    wf = WindowedFlow(rhs, vdd, w, flow([[ta]], [tb]))
    ref = solve_ivp(lambda t, y: [rhs(t, y[0])], (0.0, w), [vdd], method="LSODA", rtol=1e-12,
                    atol=1e-12, dense_output=True)
    ts = np.linspace(0.0, w, 2001)
    np.testing.assert_allclose(wf.at([vdd], ts)[:, 0], ref.sol(ts)[0], rtol=0,
                               atol=TURN_ON_V_TOL)
    hb = b.hbridge
    worst = 0.0
    for level in (hb.v_in_fall_v, hb.v_in_rise_v):
        t, k = wf.first_crossing([vdd], [((1.0,), level, -1)], 0.0, w)
        vals = ref.sol(ts)[0]
        j = int(np.flatnonzero((vals[:-1] > level) & (vals[1:] <= level))[0])
        from scipy.optimize import brentq

        t_ref = brentq(lambda t, lv=level: ref.sol(t)[0] - lv, ts[j], ts[j + 1], xtol=1e-18)
        slope = abs(rhs(t_ref, level))
        assert k == 0 and abs(t - t_ref) * slope <= TURN_ON_V_TOL
        worst = max(worst, abs(t - t_ref))
    return worst


@given(st.floats(1.0, 1e4), st.floats(-5.0, 5.0), st.floats(0.0, 1.2))
@settings(max_examples=25, deadline=None, derandomize=True)
def test_one_time_and_many_times_agree_exactly(rate, x0, frac):
    """``at`` with one time (the engine's re-anchors, evaluated in plain floats) returns what
    the vectorised evaluation of many returns, to the bit, inside and past the window."""
    tail = flow([[-rate]], [rate])
    w = 3.0 / rate
    wf = WindowedFlow(_make_rhs(rate, 1.0), x0, w, tail)
    t = frac * w
    one = wf.at([x0], [t])
    many = wf.at([x0], [t, 0.5 * w, 2.0 * w])
    assert one.shape == (1, 1) and one[0, 0] == many[0, 0]
    moved = wf.shifted(0.25 * w)
    assert moved.at([moved.x0], [t * 0.5])[0, 0] == moved.at([moved.x0], [t * 0.5, w])[0, 0]
