"""The brake's free-wheel diode: the bridge's pieces (blocks/hbridge.py) and the event
engine following them, against an independent integration of the same circuit in which the
diode is a clamp of the half-bridge drop (no guards, no modes)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from reflexsim.blocks import gripper as grp
from reflexsim.blocks import hbridge as hb
from reflexsim.params import BoardParams, with_value
from reflexsim.simulation import simulate

#: The engine solves each piece exactly (matrix exponentials, ~1e-12); DOP853 at rtol 1e-11
#: over one 0.6 ms brake, kinked where the diode turns off, stays well inside 1e-7 of the
#: diode's turn-on current (a micro-amp in amperes).
CURRENT_TOL_REL = 1e-7


@pytest.mark.parametrize("style", ["mosfet", "l298"])
def test_brake_pieces_are_continuous_and_cover_the_current(style):
    p = hb.HBridgeParams(style=style)
    pieces = hb.drive_segments("brake", 30.0, p)
    i_d = hb.brake_diode_current_a(p)
    _, r = hb.drive_source("brake", 30.0, p)
    assert i_d == pytest.approx(2.0 * p.v_diode_v / r, rel=1e-15)
    assert pieces[0][0] == -math.inf and pieces[-1][1] == math.inf
    for (_, hi, v0, r0), (lo, _, v1, r1) in zip(pieces, pieces[1:], strict=False):
        assert hi == lo
        # the bridge's voltage is continuous where the diode turns on: both give 2 v_d
        assert v0 - r0 * hi == pytest.approx(v1 - r1 * lo, rel=1e-12)
    # beyond the turn-on the conducting half holds v_d, the other drops i r / 2
    _, _, v, rr = pieces[hb.segment_at(pieces, 2.0 * i_d)]
    assert v - rr * 2.0 * i_d == pytest.approx(-(p.v_diode_v + 0.5 * r * 2.0 * i_d))
    assert hb.segment_at(pieces, i_d) == hb.segment_at(pieces, 0.0) == 1
    assert hb.segment_at(pieces, -i_d) == 1


def test_brake_pieces_limits():
    ideal = hb.HBridgeParams(r_on_ohm=0.0)
    assert hb.brake_diode_current_a(ideal) == math.inf
    assert hb.drive_segments("brake", 30.0, ideal) == ((-math.inf, math.inf, 0.0, 0.0),)
    zero_drop = hb.HBridgeParams(v_diode_v=0.0)
    assert hb.drive_segments("brake", 30.0, zero_drop) == (
        (-math.inf, math.inf, 0.0, 0.5 * zero_drop.r_on_ohm),)
    fwd = hb.drive_segments("forward", 30.0, hb.HBridgeParams())
    assert fwd == ((-math.inf, math.inf) + hb.drive_source("forward", 30.0, hb.HBridgeParams()),)


def _reference_brake(board: BoardParams, x0: np.ndarray, span: float) -> np.ndarray:
    """``[i, ω]`` after ``span`` (s) of brake from ``x0``, the shaft turning forward: each
    low side drops ``i r / 2``, the one the current flows up through at most ``v_d`` (its
    diode takes the rest)."""
    mp, hp = board.motor, board.hbridge
    _, r = hb.drive_source("brake", 0.0, hp)
    jt = grp.shaft_inertia_kg_m2(board.gripper, mp)
    tc = grp.shaft_coulomb_n_m(board.gripper, mp)
    k = mp.k_v_s_per_rad

    def rhs(_t, x):
        i, w = x
        v_bridge = -0.5 * r * i - float(np.clip(0.5 * r * i, -hp.v_diode_v, hp.v_diode_v))
        return [(v_bridge - mp.r_ohm * i - k * w) / mp.l_h, (k * i - mp.b_n_m_s * w - tc) / jt]

    sol = solve_ivp(rhs, (0.0, span), x0, method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success
    return sol.y[:, -1]


def _brakes(board: BoardParams):
    """The brain-only run's brake intervals whose start current passes the diode's turn-on
    with the shaft turning forward throughout: ``(x_start, x_end, span)``."""
    res = simulate(board)
    tr, ev = res.trace, res.events
    t = tr.t_s
    n = board.motor.gear_ratio
    x = np.stack((tr["i_motor"], tr["omega_out"] * n))
    states = [(e.t_s, e.data["state"]) for e in ev.of_kind("bridge.state")]
    stalls = [e.t_s for e in ev.of_kind("motor.stall")]
    i_d = hb.brake_diode_current_a(board.hbridge)
    out = []
    for (t0, s0), (t1, _) in zip(states, states[1:], strict=False):
        if s0 != "brake" or any(t0 <= ts <= t1 for ts in stalls):
            continue
        j0 = np.nonzero(t == t0)[0][-1]   # after the change
        j1 = np.nonzero(t == t1)[0][0]    # before the next one
        if x[0, j0] > i_d and np.all(x[1, j0:j1 + 1] > 0.0):
            out.append((x[:, j0], x[:, j1], t1 - t0))
    return out


@pytest.mark.parametrize("style", ["mosfet", "l298"])
def test_engine_brake_follows_the_diode_low_ohm(style):
    """The issue's case (8 ohm at 30 V) and a 4 ohm motor: brakes start above the diode's
    turn-on, and the engine follows it."""
    for r_ohm in (4.0, 8.0):
        b = with_value(BoardParams(), "motor.r_ohm", r_ohm)
        b = replace(b, hbridge=replace(b.hbridge, style=style, override_enabled=False))
        brakes = _brakes(b)
        assert len(brakes) >= 2
        _check_brakes(b, brakes)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(style=st.sampled_from(["mosfet", "l298"]), r_ohm=st.floats(2.0, 10.0),
       motor_v=st.floats(15.0, 30.0), v_diode=st.floats(0.4, 1.2))
def test_engine_brake_follows_the_diode(style, r_ohm, motor_v, v_diode):
    """Brain-only PWM (forward / brake) of a low-ohm motor: every brake that starts above
    the diode's turn-on ends where the guard-free integration ends (boards whose current
    stays below it are skipped; the fixed cases above always reach it)."""
    b = with_value(with_value(BoardParams(), "motor.r_ohm", r_ohm), "supply.motor_v", motor_v)
    b = replace(b, hbridge=replace(b.hbridge, style=style, v_diode_v=v_diode,
                                   override_enabled=False))
    brakes = _brakes(b)
    assume(brakes)
    _check_brakes(b, brakes)


def _check_brakes(b: BoardParams, brakes) -> None:
    i_d = hb.brake_diode_current_a(b.hbridge)
    for x0, x1, span in brakes[:5]:
        ref = _reference_brake(b, x0, span)
        assert abs(x1[0] - ref[0]) <= CURRENT_TOL_REL * i_d, (x0, x1, ref, span)
        assert x1[1] == pytest.approx(ref[1], rel=1e-7)


def test_default_board_never_reaches_the_diode():
    """The paper's board (16 ohm, 30 V, DRV8871): the largest current, the stall current,
    stays below the diode's turn-on, so its race is the one without the diode."""
    b = BoardParams()
    _, r = hb.drive_source("forward", b.supply.motor_v, b.hbridge)
    assert b.supply.motor_v / (b.motor.r_ohm + r) < hb.brake_diode_current_a(b.hbridge)
