"""Part models against analytic cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import comparator as cmp
from reflexsim.blocks import gripper as grp
from reflexsim.blocks import hbridge as hb
from reflexsim.blocks import motor as mot
from reflexsim.blocks import thermistor as ntc
from reflexsim.blocks import timer555 as t555
from reflexsim.linear import flow
from reflexsim.params import ThermistorParams

#: Relative tolerance of closed forms evaluated in double precision.
RTOL_CLOSED_FORM = 1e-9


def test_divider_operating_point_at_25c(board):
    p = board.thermistor
    v = float(ntc.divider_voltage_v(25.0, 5.0, 0.0, p))
    r_load = 1.0 / (1.0 / p.r_fixed_ohm + 1.0 / p.adc_input_ohm)
    assert v == pytest.approx(5.0 * r_load / (p.r25_ohm + r_load), rel=RTOL_CLOSED_FORM)
    # The bias current flowing out of the comparator input raises the node by I·(R_ntc ∥ R_load).
    vb = float(ntc.divider_voltage_v(25.0, 5.0, 25e-9, p))
    r_th = 1.0 / (1.0 / p.r25_ohm + 1.0 / r_load)
    assert vb - v == pytest.approx(25e-9 * r_th, rel=1e-6)


@pytest.mark.parametrize("model", ["beta", "steinhart-hart"])
@given(temp=st.floats(min_value=-40.0, max_value=150.0))
def test_ntc_and_divider_inverses(model, temp):
    p = ThermistorParams(model=model)
    r = ntc.ntc_resistance_ohm(temp, p)
    assert float(ntc.ntc_temperature_c(r, p)) == pytest.approx(temp, abs=1e-9)
    v = ntc.divider_voltage_v(temp, 5.0, 25e-9, p)
    assert float(ntc.divider_temperature_c(v, 5.0, 25e-9, p)) == pytest.approx(temp, abs=1e-7)


def test_beta_model_hits_r25_and_steinhart_hart_default_is_the_same_part():
    assert float(ntc.ntc_resistance_ohm(25.0, ThermistorParams())) == pytest.approx(10e3)
    sh = float(ntc.ntc_temperature_c(10e3, ThermistorParams(model="steinhart-hart")))
    assert abs(sh - 25.0) < 1.0  # the typical-fit coefficients describe a 10 kΩ part


def test_555_pulse_is_ln3_rc(board):
    p = board.timer555
    a, b = t555.capacitor_flow(False, p)
    fl = flow([[a]], [b])
    t, k = fl.first_crossing([0.0], [((1.0,), t555.threshold_level_v(p), 1)], 0.0, 10.0)
    assert k == 0
    assert t == pytest.approx(math.log(3.0) * p.r_timing_ohm * p.c_timing_f, rel=1e-12)
    assert t555.pulse_width_s(p) == pytest.approx(t, rel=1e-12)


@pytest.mark.parametrize("q,trig_low,thresh_high,reset_low,expected", [
    (False, True, False, False, True),
    (True, True, True, False, True),   # set-dominant: trigger held low keeps Q high
    (True, False, True, False, False),
    (True, False, False, False, True),
    (True, True, False, True, False),  # reset wins over everything
    (False, True, True, True, False),
], ids=["trigger-sets", "trigger-dominates-threshold", "threshold-resets", "holds",
        "reset-wins", "reset-wins-all"])
def test_555_latch_truth_table(q, trig_low, thresh_high, reset_low, expected):
    assert t555.latch(q, trig_low, thresh_high, reset_low) is expected


def test_comparator_output_rc_edge_and_response_time(board):
    p = board.comparator
    a, b = cmp.output_flow(False, 5.0, p)
    fl = flow([[a]], [b])
    tau = p.pullup_ohm * p.load_c_f
    v_tau = float(fl.at([0.0], [tau])[0, 0])
    assert v_tau == pytest.approx(5.0 * (1.0 - math.exp(-1.0)), rel=RTOL_CLOSED_FORM)
    # Datasheet points: 1.3 µs at 5 mV step overdrive, ~0.3 µs at large overdrive.
    assert cmp.response_delay_s(5e-3, 0.0, p) == pytest.approx(1.3e-6, rel=1e-9)
    assert cmp.response_delay_s(1.0, 0.0, p) == pytest.approx(0.305e-6, rel=1e-9)
    # A slow exponential approach integrates the same charge: check the integral.
    vf, tau_in = 0.05, 1.0
    d = cmp.response_delay_s(vf, tau_in, p) - p.t_prop_s
    charge = vf * (d - tau_in * (1 - math.exp(-d / tau_in)))
    assert charge == pytest.approx(p.overdrive_charge_v_s, rel=1e-9)
    assert math.isinf(cmp.response_delay_s(0.0, 1.0, p))


#: The delay's charge equation loses relative precision where the approach is slow against
#: the delay (t << τ: ``t - τ(1 - e^{-t/τ})`` cancels to ``t²/2τ``): ε·2τ/t reaches 1e-10 over
#: the drawn range, whatever solver finds the root.
DELAY_RTOL = 1e-9


@given(st.floats(1e-6, 10.0), st.floats(1e-9, 1e3), st.floats(1e-12, 1e-6))
@settings(max_examples=200, deadline=None, derandomize=True)
def test_response_delay_solves_its_charge_equation(vf, tau_in, charge):
    """Over the whole range of overdrives, input time constants and overdrive charges, the
    delay (Newton's method from the convex side) is the root of its charge equation, as an
    independent bracketing solver (scipy's brentq) finds it."""
    from dataclasses import replace

    from scipy.optimize import brentq

    from reflexsim.params import BoardParams

    p = replace(BoardParams().comparator, overdrive_charge_v_s=charge)

    def g(t: float) -> float:
        return vf * (t - tau_in * -math.expm1(-t / tau_in)) - charge

    hi = charge / vf + tau_in
    got = cmp.response_delay_s(vf, tau_in, p) - p.t_prop_s
    if g(hi) <= 0.0:  # e^{-hi/τ} underflows: the root is hi to the last bit
        assert got == pytest.approx(hi, rel=DELAY_RTOL)
        return
    ref = brentq(g, 0.0, hi, xtol=1e-300, rtol=1e-15, maxiter=500)
    assert got == pytest.approx(ref, rel=DELAY_RTOL)


@pytest.mark.parametrize("volts", [12.0, 30.0], ids=["12V", "30V"])
def test_motor_steady_state_speed_and_current(board, volts):
    m, g = board.motor, board.gripper
    j, tc = grp.shaft_inertia_kg_m2(g, m), grp.shaft_coulomb_n_m(g, m)
    w_ss, i_ss = mot.steady_state(volts, 0.0, tc, m)
    # Analytic: ω = (kV − Rτc)/(k² + Rb), i = (bω + τc)/k.
    k, r, bb = m.k_v_s_per_rad, m.r_ohm, m.b_n_m_s
    assert w_ss == pytest.approx((k * volts - r * tc) / (k * k + r * bb), rel=1e-12)
    assert i_ss == pytest.approx((bb * w_ss + tc) / k, rel=1e-12)
    a, b = mot.motor_flow("source", volts, 0.0, 1, j, tc, m)
    x = flow(a, b).at([0.0, 0.0, 0.0], [2.0])[0]  # 2 s ≫ mechanical time constant
    assert x[1] == pytest.approx(w_ss, rel=1e-9)
    assert x[0] == pytest.approx(i_ss, rel=1e-9)


def test_motor_no_load_speed_matches_pololu_figure(board):
    m = board.motor
    w, _ = mot.steady_state(12.0, 0.0, m.tau_coulomb_n_m, m)
    rpm_out = w / m.gear_ratio * 60 / (2 * math.pi)
    assert rpm_out == pytest.approx(450.0, rel=0.05)  # Pololu 12 V HPCB 75:1: 450 rpm


@pytest.mark.parametrize("a,b", [(-3.0, 6.0), (0.0, 2.5)], ids=["decay", "integrator"])
def test_scalar_flow_single_time_path(a, b):
    fl = flow([[a]], [b])
    for t in (0.0, 0.1, 1.7):
        assert fl.at1(np.array([1.0]), t)[0] == pytest.approx(fl.at([1.0], [t])[0, 0],
                                                              rel=1e-14)


def test_motor_electrical_time_constant(board):
    m = board.motor
    a, b = mot.motor_flow("source", 12.0, 0.565, 0, 1e-8, 0.0, m)  # rotor held
    tau = mot.electrical_tau_s(0.565, m)
    i = flow(a, b).at([0.0, 0.0, 0.0], [tau])[0, 0]
    assert i == pytest.approx(12.0 / (m.r_ohm + 0.565) * (1 - math.exp(-1.0)), rel=1e-9)


def test_bridge_truth_table_and_override(board):
    p = board.hbridge
    assert [hb.bridge_state(*x) for x in [(1, 0), (0, 1), (0, 0), (1, 1)]] == [
        "forward", "reverse", "coast", "brake"]
    # Reflex fired: Q high, Q̄ low force forward whatever the MCU says.
    for cmd in [(False, False), (True, True), (False, True)]:
        assert hb.bridge_state(*hb.override_mux(*cmd, True, False, p)) == "forward"
    v, r = hb.drive_source("forward", 30.0, hb.HBridgeParams(style="l298"))
    assert v == pytest.approx(30.0 - 1.2) and r == 1.0
    with pytest.raises(ValueError):
        hb.drive_source("coast", 30.0, p)


@given(st.lists(st.floats(min_value=-50, max_value=-0.1), min_size=2, max_size=3, unique=True),
       st.floats(min_value=-1.0, max_value=1.0))
def test_eigen_path_agrees_with_matrix_exponential(rates, level):
    rng = np.random.default_rng(0)
    n = len(rates)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    a = q @ np.diag(rates) @ q.T
    b = rng.normal(size=n)
    fl = flow(a, b)
    from scipy.linalg import expm

    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n] = a, b
    x0 = rng.normal(size=n)
    for t in (0.0, 0.01, 0.3, 2.0):
        ref = expm(m * t)[:n] @ np.append(x0, 1.0)
        np.testing.assert_allclose(fl.at(x0, [t])[0], ref, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(fl.at1(x0, t), ref, rtol=1e-8, atol=1e-10)


@given(st.floats(0.05, 50.0), st.floats(0.5, 200.0), st.floats(0.0, 5.0))
@settings(max_examples=30, deadline=None)
def test_complex_modes_agree_with_matrix_exponential(decay, omega, integrator_gain):
    """Oscillating modes (an underdamped motor) use the complex modal form, real part taken:
    the same trajectory and crossings as the augmented matrix exponential."""
    from scipy.linalg import expm

    a = np.array([[-decay, -omega, 0.0], [omega, -decay, 0.0], [0.0, integrator_gain, 0.0]])
    b = np.array([1.0, -0.5, 0.0])
    fl = flow(a, b)
    m = np.zeros((4, 4))
    m[:3, :3], m[:3, 3] = a, b
    x0 = np.array([0.3, -0.2, 0.1])
    for t in (0.0, 0.003, 0.07, 1.3, 9.0):
        ref = expm(m * t)[:3] @ np.append(x0, 1.0)
        np.testing.assert_allclose(fl.at(x0, [t])[0], ref, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(fl.at1(x0, t), ref, rtol=1e-8, atol=1e-10)


def test_fet_level1_current_is_continuous_and_matches_the_on_resistance(board):
    from reflexsim.blocks import fet_inverter as fet

    p = board.fet
    vgs = 4.5
    vov = vgs - p.vgs_th_v
    lin = float(fet.drain_current_a(vgs, vov * (1 - 1e-12), p))
    sat = float(fet.drain_current_a(vgs, vov * (1 + 1e-12), p))
    assert lin == pytest.approx(sat, rel=1e-9)
    # Small V_DS: the level-1 FET is the resistance R(V_GS) the datasheet figure gives.
    vds = 1e-6
    assert vds / float(fet.drain_current_a(vgs, vds, p)) == pytest.approx(
        fet.rds_on_ohm(vgs, p), rel=1e-6)
    assert float(fet.drain_current_a(p.vgs_th_v - 0.1, 5.0, p)) == 0.0


def test_board_inverter_turn_on_follows_the_level1_drain(board):
    """The engine's Q̄ fall (windowed numeric flow) agrees with a direct integration of the
    block's drain equation under the same closed-form gate edge."""
    from scipy.integrate import solve_ivp

    from reflexsim.blocks import fet_inverter as fet
    from reflexsim.simulation import simulate

    res = simulate(board, brain=False)
    fire = res.events.first("monostable.fire").t_s
    tr = res.trace.window(fire, fire + 2e-6)
    t5, vdd = board.timer555, board.supply.logic_v
    hi, lo = t555.output_level_v(True, t5), t555.output_level_v(False, t5)
    tau = t555.output_tau_s(True, t5)
    t_on = fire + tau * math.log((hi - lo) / (hi - board.fet.vgs_th_v))

    def rhs(t, y):
        vgs = hi + (lo - hi) * math.exp(-(t - fire) / tau)
        return [float(fet.drain_dvdt(y[0], vgs, vdd, board.fet))]

    sol = solve_ivp(rhs, (t_on, fire + 2e-6), [vdd], method="LSODA", rtol=1e-10, atol=1e-10,
                    dense_output=True)
    m = tr.t_s > t_on
    # Both integrate the same ODE to 1e-9: agreement to 1 mV on a 5 V swing.
    np.testing.assert_allclose(tr["v_qbar"][m], sol.sol(tr.t_s[m])[0], atol=1e-3)
