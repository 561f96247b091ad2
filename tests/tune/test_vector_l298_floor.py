"""The vectorised reflex path on the L298's two-piece source (its low-current floor below the
knee, its affine drop above, :func:`reflexsim.blocks.hbridge.drive_segments`) against the
scalar engine, which switches piece on its current guards, and against an independent ODE
solve of the drop law."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from reflexsim.blocks import hbridge as hb
from reflexsim.params import BoardParams, with_value
from reflexsim.simulation import simulate
from reflexsim.vector import reflex_batch

from ..boards import drive_events, drive_train

#: As in test_vector.py: both sides solve the same closed forms to double precision (here
#: also the knee crossings: Brent's method at 1e-15 s in the engine, safeguarded Newton steps
#: to a few ulp here); 1e-12 leaves three orders of magnitude for the chain's rounding.
TIME_REL_TOL = 1e-12
EVENTS = {"t_trip_s": "comparator.trip", "t_fire_s": "monostable.fire",
          "t_forward_s": "reflex.fired", "t_release_s": "release.clear",
          "t_stop_open_s": "motor.stall"}
L298 = with_value(BoardParams(), "hbridge.style", "l298")

#: One variant per column: below the knee throughout (12 V), across it up and down (the
#: default 30 V), a high supply into a light load, a low-ohm motor whose running current
#: stays above the knee, a floor below the constant part (one piece), no series resistance
#: (the floor at every current), and a high floor.
VARIANTS: dict[str, list[float]] = {
    "supply.motor_v": [12.0, 30.0, 46.0, 20.0, 30.0, 30.0, 20.0],
    "motor.r_ohm": [16.0, 16.0, 60.0, 4.0, 16.0, 16.0, 16.0],
    "hbridge.v_floor_v": [2.0, 2.0, 2.0, 2.0, 1.0, 2.0, 3.5],
    "hbridge.r_sat_ohm": [1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
    "scenario.object_temp_c": [60.0, 70.0, 55.0, 80.0, 65.0, 60.0, 90.0],
}


def _engine(board) -> dict[str, float]:
    ev = simulate(board, brain=False, record=False).events
    return {k: (np.nan if ev.first(kind) is None else ev.first(kind).t_s)
            for k, kind in EVENTS.items()}


def _assert_agree(vec, j, ref):
    assert np.isfinite(ref["t_release_s"])  # the comparison is about releasing boards
    for key, t_ref in ref.items():
        np.testing.assert_allclose(vec[key][j], t_ref, rtol=TIME_REL_TOL, atol=0,
                                   err_msg=f"variant {j}: {key}")


def test_vector_matches_engine_per_variant_on_the_floor():
    """A batch mixing the cases (the piecewise path runs per variant) agrees with the engine
    variant by variant."""
    vec = reflex_batch(L298, {k: np.array(v) for k, v in VARIANTS.items()}, brain=False)
    n = len(next(iter(VARIANTS.values())))
    for j in range(n):
        b = L298
        for name, vals in VARIANTS.items():
            b = with_value(b, name, vals[j])
        _assert_agree(vec, j, _engine(b))


def test_the_floor_moves_the_l298_release():
    """At 12 V the whole motion is on the floor (the stall current (12 - 2) / 16 A stays
    below the 0.8 A knee): the release is later than the affine law's (1.56 V at 0.36 A:
    more voltage), and the engine says the same."""
    b12 = with_value(L298, "supply.motor_v", 12.0)
    affine = with_value(b12, "hbridge.v_floor_v", 0.0)
    t_floor = reflex_batch(b12, brain=False)["t_release_s"][0]
    t_affine = reflex_batch(affine, brain=False)["t_release_s"][0]
    assert t_floor > t_affine
    assert t_floor == pytest.approx(_engine(b12)["t_release_s"], rel=TIME_REL_TOL)
    assert t_affine == pytest.approx(_engine(affine)["t_release_s"], rel=TIME_REL_TOL)


def test_complex_modes_on_the_floor():
    """A 0.5 H winding (complex [i, ω] modes: the grid-bracketed crossings) across the knee."""
    b = with_value(with_value(L298, "motor.l_h", 0.5), "scenario.duration_s", 5.0)
    _assert_agree(reflex_batch(b, brain=False), 0, _engine(b))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(motor_v=st.floats(4.5, 46.0), r_ohm=st.floats(4.0, 60.0),
       v_floor=st.floats(0.0, 3.5), v_sat=st.floats(0.5, 2.0), r_sat=st.floats(0.0, 3.0),
       k=st.floats(2.5e-3, 3.5e-3), object_temp_c=st.floats(50.0, 90.0))
def test_vector_matches_engine_over_the_l298_range(motor_v, r_ohm, v_floor, v_sat, r_sat, k,
                                                     object_temp_c):
    """Over the L298's supply, the loads and the drop law's parameters: the same event
    times, whichever pieces the current passes through."""
    b = L298
    for name, x in {"supply.motor_v": motor_v, "motor.r_ohm": r_ohm,
                    "hbridge.v_floor_v": v_floor, "hbridge.v_sat_v": v_sat,
                    "hbridge.r_sat_ohm": r_sat, "motor.k_v_s_per_rad": k,
                    "scenario.object_temp_c": object_temp_c}.items():
        b = with_value(b, name, x)
    ref = _engine(b)
    assume(np.isfinite(ref["t_release_s"]))
    _assert_agree(reflex_batch(b, brain=False), 0, ref)


#: The ODE solver's own accuracy: rtol 1e-11 per step, accumulated over ~1e3 steps; the
#: running peak is read on a 200k-point grid (a flat maximum: second order in the step).
ODE_TOL = 1e-8


@pytest.mark.parametrize("motor_v", [12.0, 30.0])
def test_overdrive_stress_against_an_ode_of_the_drop_law(motor_v):
    """Peak current and ∫i²R over the overdrive against an independent stiff ODE solve whose
    bridge is the drop law ``max(v_floor, v_sat + r_sat i)`` itself (no pieces, no guards):
    held until break-away, running, stalled at the open stop."""
    b = with_value(L298, "supply.motor_v", motor_v)
    out = reflex_batch(b)
    m, hp = b.motor, b.hbridge
    v = b.supply.motor_v
    _, j, ts, tc, theta_open = drive_train(b)
    state = {"moving": False, "stopped": False}

    def rhs(t, x):
        i, w, th, e = x
        drop = max(hp.v_floor_v, hp.v_sat_v + hp.r_sat_ohm * i)
        di = (v - drop - m.r_ohm * i - m.k_v_s_per_rad * w) / m.l_h
        moving = state["moving"] and not state["stopped"]
        dw = (m.k_v_s_per_rad * i - m.b_n_m_s * w - tc) / j if moving else 0.0
        return [di, dw, w, m.r_ohm * i * i]

    breakaway, stop = drive_events(m, ts, theta_open)

    def knee(t, x):  # a step boundary at the law's kink, so no step straddles it
        return x[0] - hb.l298_knee_current_a(hp)

    t_od = out["overdrive_s"][0]
    kw = dict(method="Radau", rtol=1e-11, atol=[1e-13, 1e-9, 1e-11, 1e-13],
              dense_output=True)
    s1 = solve_ivp(rhs, (0, t_od), [0, 0, 0, 0], events=[breakaway, knee], **kw)
    t1, x1 = s1.t_events[0][0], s1.y_events[0][0]
    state["moving"] = True
    s2 = solve_ivp(rhs, (t1, t_od), x1, events=[stop, knee], **kw)
    tt = np.linspace(s2.t[0], s2.t[-1], 200001)
    i_run_max = float(np.max(s2.sol(tt)[0]))
    last = s2
    if s2.t_events[0].size:  # at the open stop before the override ends
        state["stopped"] = True
        x2 = s2.y_events[0][0].copy()
        x2[1] = 0.0
        last = solve_ivp(rhs, (s2.t_events[0][0], t_od), x2, events=[knee], **kw)
        assert out["t_stop_open_s"][0] - out["t_forward_s"][0] == pytest.approx(
            s2.t_events[0][0], rel=ODE_TOL)
    i_od_max = max(i_run_max, float(np.max(last.y[0])), float(np.max(s1.y[0])))
    assert out["i_peak_run_a"][0] == pytest.approx(i_run_max, rel=ODE_TOL)
    assert out["i_peak_overdrive_a"][0] == pytest.approx(i_od_max, rel=ODE_TOL)
    assert out["winding_energy_j"][0] == pytest.approx(last.y[3, -1], rel=ODE_TOL)
