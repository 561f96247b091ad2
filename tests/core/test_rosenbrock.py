"""The scalar Rodas3 integrator (reflexsim.rosenbrock): its order, closed forms, stiffness,
and the FET's turn-on against scipy over the inverter's whole parameter space."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from reflexsim import rosenbrock
from reflexsim.blocks import fet_inverter as fet
from reflexsim.blocks.fet_inverter import FetInverterParams
from reflexsim.errors import ParameterError


def _riccati(c: float):
    """``x' = −2 t x²``: ``x = 1 / (t² + c)`` (nonlinear and non-autonomous, so the step's
    ∂f/∂t term counts)."""
    return (lambda t, x: -2.0 * t * x * x), (lambda t: 1.0 / (t * t + c)), \
        (lambda t, x: (-4.0 * t * x, -2.0 * x * x))


#: Four halvings of the step from 0.1: the local error over h⁴ (order 3) and the estimate
#: over h³ (order 2) at the smallest step within this factor of their largest at the first
#: two (higher-order terms move them; measured ≤ 2.9 and ≤ 1.3 over c, t₀). A method one
#: order lower grows them eightfold.
ORDER_GROWTH = 4.0


@given(st.floats(0.5, 4.0), st.floats(0.0, 2.0))
@settings(max_examples=30, deadline=None, derandomize=True)
def test_one_step_is_third_order_and_its_estimate_second(c, t0):
    """Local error ``O(h⁴)`` and embedded estimate ``O(h³)`` on ``x' = −2 t x²`` (a wrong
    coefficient, or a wrong ∂f/∂t term, lowers an order)."""
    f, exact, jac = _riccati(c)
    errs, ests = [], []
    for k in range(5):
        h = 0.1 / 2 ** k
        x = exact(t0)
        j, dfdt = jac(t0, x)
        xn, est = rosenbrock.step(f, t0, x, f(t0, x), j, dfdt, h)
        errs.append(abs(xn - exact(t0 + h)) / h ** 4)
        ests.append(abs(est) / h ** 3)
    assert errs[-1] <= ORDER_GROWTH * max(errs[:2])
    assert ests[-1] <= ORDER_GROWTH * max(ests[:2])


def test_one_step_orders_are_not_higher_than_claimed():
    """The same equation at t₀ = 1, where no leading coefficient vanishes: the ratios' log₂
    within 0.3 of 4 (local error) and 3 (estimate) at the smallest steps."""
    f, exact, jac = _riccati(1.0)
    out = []
    for h in (0.0125, 0.00625):
        x = exact(1.0)
        j, dfdt = jac(1.0, x)
        xn, est = rosenbrock.step(f, 1.0, x, f(1.0, x), j, dfdt, h)
        out.append((abs(xn - exact(1.0 + h)), abs(est)))
    assert math.log2(out[0][0] / out[1][0]) == pytest.approx(4.0, abs=0.3)
    assert math.log2(out[0][1] / out[1][1]) == pytest.approx(3.0, abs=0.3)


def test_stability_function_is_l_stable():
    """One step of ``x' = z x`` from 1 (h = 1) is the method's stability function ``R(z)``:
    within the unit circle on the imaginary axis (A-stable; rounding aside) and going to 0
    as z → −∞ (L-stable: Rodas3 is stiffly accurate, ``R(z) ≈ −8/(3z)``), and e^z to third
    order near 0."""
    def r(z: complex) -> complex:
        return rosenbrock.step(lambda t, x: z * x, 0.0, 1.0 + 0j, z, z, 0.0, 1.0)[0]

    assert max(abs(r(1j * y)) for y in np.logspace(-3.0, 6.0, 400)) <= 1.0 + 1e-12
    assert abs(r(complex(-1e8))) <= 3e-8
    for z in (0.01, -0.01, 0.01j):
        assert abs(r(z) - np.exp(z)) <= abs(z) ** 4  # local error O(z⁴)


#: Tolerances of the closed-form runs (relative and absolute).
TOL = 1e-6
#: The tolerance holds per step, not globally: where the equation hardly damps what earlier
#: steps left (λ = −0.1 against a forcing of three periods, 700 steps) the errors add up,
#: measured to 14 TOL; stiff runs stay within a few TOL.
GLOBAL_TOL = 20 * TOL


@given(lam=st.floats(-1e7, -0.1), omega=st.floats(0.1, 20.0), amp=st.floats(-5.0, 5.0),
       x0=st.floats(-5.0, 5.0))
@settings(max_examples=40, deadline=None, derandomize=True)
def test_linear_equation_against_its_closed_form(lam, omega, amp, x0):
    """``x' = λ (x − g) + g'`` with ``g = amp · sin(ω t) + 1``: ``x = g + (x₀ − 1) e^{λt}``,
    from non-stiff (λ = −0.1) to stiff (λ = −10⁷ on a unit interval). The dense output holds
    the closed form everywhere, and the stiff runs take far fewer steps than an explicit
    method's stability limit (2.8/|λ|: 3.6 million at λ = −10⁷) would need (measured: at
    most 4100; the dense output's defect control, not the method's stability, limits them)."""
    def g(t):
        return amp * math.sin(omega * t) + 1.0

    def f(t, x):
        return lam * (x - g(t)) + amp * omega * math.cos(omega * t)

    sol = rosenbrock.integrate(f, x0, 1.0, rtol=TOL, atol=TOL)
    ts = np.linspace(0.0, 1.0, 1001)
    exact = amp * np.sin(omega * ts) + 1.0 + (x0 - 1.0) * np.exp(lam * ts)
    scale = 1.0 + np.abs(exact)
    assert np.max(np.abs(sol.values(ts) - exact) / scale) <= GLOBAL_TOL
    assert sol(0.37) == pytest.approx(float(sol.values([0.37])[0]), rel=1e-15, abs=1e-15)
    assert sol.t[0] == 0.0 and sol.t[-1] == 1.0 and np.all(np.diff(sol.t) > 0)
    assert sol.t.size <= 5000


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="t_end"):
        rosenbrock.integrate(lambda t, x: -x, 1.0, 0.0, rtol=1e-6, atol=1e-6)
    with pytest.raises(ValueError, match="rtol and atol"):
        rosenbrock.integrate(lambda t, x: -x, 1.0, 1.0, rtol=0.0, atol=1e-6)
    with pytest.raises(FloatingPointError):  # blows up at t = 1: the step underflows
        rosenbrock.integrate(lambda t, x: x * x, 1.0, 2.0, rtol=1e-6, atol=1e-6)


# --------------------------------------------------------------- the FET's turn-on
@st.composite
def fets(draw):
    """Any valid inverter (every field over its declared range, log-uniform where the range
    spans decades), a 555-like gate edge from the threshold to a high level above it, and a
    logic supply (the drain's pull-up)."""
    vth = draw(st.floats(0.8, 3.0))
    rref = 10 ** draw(st.floats(-2.0, 2.0))
    rs = rref * draw(st.floats(0.0, 0.99))
    vref = draw(st.floats(3.0, 20.0))
    pullup = 10 ** draw(st.floats(1.0, 7.0))
    load = 10 ** draw(st.floats(-12.0, -6.0))
    try:
        p = FetInverterParams(vgs_th_v=vth, rds_on_ref_ohm=rref, r_series_ohm=rs,
                              rds_on_ref_vgs_v=vref, pullup_ohm=pullup, load_c_f=load)
    except ParameterError:
        assume(False)
    high = draw(st.floats(vth + 0.1, 16.0))  # the 555's high level: up to its 16 V supply
    tau = 10 ** draw(st.floats(-9.0, -4.0))  # its rise time over ln 9: 2 ns to 0.2 ms
    vdd = draw(st.floats(4.5, 5.5))  # supply.logic_v's range
    return p, high, tau, vdd


#: The turn-on's contract (reflexsim.nonlinear.RTOL, ATOL_V = 1e-5): the drain within 0.5 mV
#: of a 1e-12 run on its swing of a few volts (tests/core/test_nonlinear.py derives the
#: crossing-time bound from it). Measured over this space (200 random draws): ≤ 3.2e-4 V;
#: scipy's LSODA at the same tolerances, which the windowed flow used before: ≤ 5.3e-4 V.
TURN_ON_V_TOL = 5e-4


#: Two corners that once failed. A drain pulled onto a few tens of nanovolts by a 0.02 Ω
#: channel against 1.9 MΩ: the law used to stop the current at 0 V, so trial stages that
#: overshot below 0 V saw another equation, and the steps chattered around 0 V for ever. A
#: drain that falls in a few picoseconds (2 pF, 2.3 MΩ): a stiff step jumped over the fall
#: and the cubic between its right end points was 0.05 V off (the dense output's defect
#: control now rejects such a step).
_CHATTER = (FetInverterParams(vgs_th_v=2.2887, rds_on_ref_ohm=0.017507, r_series_ohm=0.009717,
                              rds_on_ref_vgs_v=7.6147, pullup_ohm=1.8963e6,
                              load_c_f=2.4282e-12), 11.633, 4.0763e-7, 5.0)
_JUMP = (FetInverterParams(vgs_th_v=0.81563, rds_on_ref_ohm=0.04858, r_series_ohm=0.0082175,
                           rds_on_ref_vgs_v=11.557, pullup_ohm=2.2921e6, load_c_f=2.1669e-12),
         1.5870, 8.3786e-7, 5.0)
#: Steps of a turn-on (measured: at most 353 over 200 random draws of this space, 98 at the
#: board's defaults); the chatter above took more than 100,000.
MAX_TURN_ON_STEPS = 1000


@given(fets())
@example(_CHATTER)
@example(_JUMP)
@settings(max_examples=12, deadline=None, derandomize=True)
def test_turn_on_against_scipy_over_the_parameter_space(case):
    """The integrator the windowed flow uses, at the flow's tolerances, against scipy's Radau
    (implicit Runge–Kutta, order 5: another method, its own step control) at 1e-12, over the
    inverter's whole parameter space: from drains that fall in picoseconds onto a few
    nanovolts (0.01 Ω against 10 MΩ) to ones that barely move."""
    from scipy.integrate import solve_ivp

    from reflexsim.nonlinear import ATOL_V, RTOL

    p, high, tau, vdd = case
    f = fet.turn_on_dvdt(p, vdd, p.vgs_th_v, high, tau)
    w = 10.0 * tau
    sol = rosenbrock.integrate(f, vdd, w, rtol=RTOL, atol=ATOL_V)
    ref = solve_ivp(lambda t, y: [f(t, y[0])], (0.0, w), [vdd], method="Radau", rtol=1e-12,
                    atol=1e-12, dense_output=True)
    assert ref.success
    ts = np.linspace(0.0, w, 2001)
    np.testing.assert_allclose(sol.values(ts), ref.sol(ts)[0], rtol=0, atol=TURN_ON_V_TOL)
    np.testing.assert_allclose(sol.x[-1], ref.y[0, -1], rtol=0, atol=TURN_ON_V_TOL)
    assert sol.t.size <= MAX_TURN_ON_STEPS


@given(fets(), st.floats(0.0, 1.0), st.floats(-1.0, 16.0))
@settings(max_examples=200, deadline=None, derandomize=True)
def test_turn_on_rhs_is_drain_dvdt_bit_for_bit(case, frac, v):
    """The integrator's fast right-hand side is :func:`drain_dvdt` under the gate edge, the
    same floating-point operations (so equal, not close), above and below 0 V."""
    p, high, tau, vdd = case
    t = frac * 10.0 * tau
    vgs = high + (p.vgs_th_v - high) * math.exp(-t / tau)
    assert fet.turn_on_dvdt(p, vdd, p.vgs_th_v, high, tau)(t, v) == fet.drain_dvdt(
        v, vgs, vdd, p)


@given(fets(), st.floats(0.0, 20.0), st.floats(1e-9, 30.0))
@settings(max_examples=100, deadline=None, derandomize=True)
def test_reverse_channel_is_the_mirror_image(case, vgs, vds):
    """Below 0 V the channel conducts backwards, ``I(−V) = −I(V)`` (scalar and array forms
    alike), so the current's slope is continuous through 0 V: the small-signal conductance
    1/R(V_GS) on both sides at ±1 µV, within 1e-5 relative (the linear region's curvature
    moves it by about V_DS / (2 V_ov) ≤ 5e-6 at 0.1 V of overdrive)."""
    p = case[0]
    assert fet.drain_current_a(vgs, -vds, p) == -fet.drain_current_a(vgs, vds, p)
    arr = fet.drain_current_a(np.array([vgs, vgs]), np.array([-vds, vds]), p)
    assert arr[0] == -arr[1] == -fet.drain_current_a(vgs, vds, p)
    if vgs > p.vgs_th_v + 0.1:
        g = 1.0 / fet.rds_on_ohm(vgs, p)
        for small in (1e-6, -1e-6):
            assert fet.drain_current_a(vgs, small, p) / small == pytest.approx(g, rel=1e-5)
