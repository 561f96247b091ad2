"""The vectorised reflex path against the scalar behavioural engine, variant by variant."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from reflexsim.params import ParameterError, with_value
from reflexsim.race import run_race
from reflexsim.simulation import simulate
from reflexsim.vector import NAN_REASONS, reflex_batch

from ..boards import drive_events, drive_train

#: Agreement of event times (relative). Both sides solve the same closed forms to double
#: precision (the engine with Brent's method at xtol 1e-15 s, this module with Newton steps to
#: a few ulp); the only numeric integration, the ~30 ns drain turn-on, is LSODA at rtol 1e-9
#: in the engine and fourth-order RK4 here, which moves a 0.7 s event by well under 1e-15 s.
#: 1e-12 leaves three orders of magnitude for rounding in the chain of crossings.
TIME_REL_TOL = 1e-12

#: Per-variant deviations from the default board (dotted field -> values), one variant per
#: column; each row changes a different link of the chain.
VARIANTS: dict[str, list[float]] = {
    "comparator.pot_ratio": [0.65, 0.60, 0.70, 0.66, 0.62, 0.68],
    "thermistor.r25_ohm": [10e3, 10.3e3, 9.8e3, 10e3, 10.1e3, 9.7e3],
    "thermistor.beta_k": [3950.0, 3990.0, 3900.0, 3950.0, 3930.0, 3970.0],
    "comparator.offset_v": [1e-3, -4e-3, 3e-3, 0.0, 2e-3, 5e-3],
    "timer555.c_timing_f": [2.2e-6, 2.0e-6, 2.5e-6, 1.0e-6, 2.2e-6, 2.4e-6],
    "motor.k_v_s_per_rad": [3e-3, 2.7e-3, 3.3e-3, 3e-3, 3.1e-3, 2.9e-3],
    "motor.r_ohm": [16.0, 14.5, 17.5, 16.0, 15.0, 18.0],
    "scenario.object_temp_c": [60.0, 70.0, 55.0, 80.0, 65.0, 90.0],
    "supply.motor_v": [30.0, 24.0, 30.0, 36.0, 12.0, 30.0],
}

EVENTS = {"t_trip_s": "comparator.trip", "t_fire_s": "monostable.fire",
          "t_forward_s": "reflex.fired", "t_release_s": "release.clear",
          "t_stop_open_s": "motor.stall"}


def _engine_times(board) -> dict[str, float]:
    ev = simulate(board, brain=False, record=False).events
    out = {}
    for key, kind in EVENTS.items():
        e = ev.first(kind)
        out[key] = np.nan if e is None else e.t_s
    return out


def _boards(base):
    n = len(next(iter(VARIANTS.values())))
    for j in range(n):
        b = base
        for name, vals in VARIANTS.items():
            b = with_value(b, name, vals[j])
        yield b


@pytest.mark.parametrize("style", ["mosfet", "l298"])
def test_vector_matches_engine_per_variant(board, style):
    base = replace(board, hbridge=replace(board.hbridge, style=style))
    vec = reflex_batch(base, {k: np.array(v) for k, v in VARIANTS.items()})
    for j, b in enumerate(_boards(base)):
        ref = _engine_times(b)
        assert np.isfinite(ref["t_release_s"])  # every variant really releases
        for key, t_ref in ref.items():
            np.testing.assert_allclose(vec[key][j], t_ref, rtol=TIME_REL_TOL, atol=0,
                                       err_msg=f"variant {j}: {key}")
        assert vec["release_latency_s"][j] == pytest.approx(
            ref["t_release_s"] - b.scenario.contact_s, rel=TIME_REL_TOL)


def test_self_heating_and_contact_at_start(board):
    b = replace(board, thermal=replace(board.thermal, self_heating=True),
                scenario=replace(board.scenario, contact_s=0.0))
    vec = reflex_batch(b)
    ref = _engine_times(b)
    for key, t_ref in ref.items():
        np.testing.assert_allclose(vec[key][0], t_ref, rtol=TIME_REL_TOL, atol=0)


def test_no_release_cases_are_nan(board):
    # Reflex disconnected: the bridge never goes forward.
    off = replace(board, hbridge=replace(board.hbridge, override_enabled=False))
    assert np.isnan(reflex_batch(off)["t_release_s"][0])
    assert np.isnan(_engine_times(off)["t_release_s"])
    # Object colder than the trip point: never trips.
    cold = with_value(board, "scenario.object_temp_c", 30.0)
    out = reflex_batch(cold)
    assert np.isnan(out["t_trip_s"][0]) and np.isnan(out["t_release_s"][0])
    assert np.isnan(_engine_times(cold)["t_trip_s"])


def test_overdrive_current_and_heating_against_ode(board):
    """Peak current and ∫i²R over the overdrive against an independent stiff ODE solve of
    the motor (held until break-away, running, then stalled at the open stop)."""
    out = reflex_batch(board)
    m = board.motor
    r = m.r_ohm + board.hbridge.r_on_ohm
    v = board.supply.motor_v
    _, j, ts, tc, theta_open = drive_train(board)
    state = {"moving": False, "stopped": False}

    def rhs(t, x):
        i, w, th, e = x
        di = (v - r * i - m.k_v_s_per_rad * w) / m.l_h
        if state["moving"] and not state["stopped"]:
            dw = (m.k_v_s_per_rad * i - m.b_n_m_s * w - tc) / j
        else:
            dw = 0.0
        return [di, dw, w, m.r_ohm * i * i]

    breakaway, stop = drive_events(m, ts, theta_open)

    t_od = out["overdrive_s"][0]
    kw = dict(method="Radau", rtol=1e-11, atol=[1e-13, 1e-9, 1e-11, 1e-13],
              dense_output=True)
    s1 = solve_ivp(rhs, (0, t_od), [0, 0, 0, 0], events=breakaway, **kw)
    state["moving"] = True
    s2 = solve_ivp(rhs, (s1.t[-1], t_od), s1.y[:, -1], events=stop, **kw)
    state["stopped"] = True
    x2 = s2.y[:, -1].copy()
    x2[1] = 0.0
    s3 = solve_ivp(rhs, (s2.t[-1], t_od), x2, **kw)
    tt = np.linspace(s2.t[0], s2.t[-1], 20001)
    k = int(np.argmax(s2.sol(tt)[0]))
    pk = minimize_scalar(lambda t: -s2.sol(t)[0], bounds=(tt[max(k - 1, 0)], tt[k + 1]),
                         method="bounded", options={"xatol": 1e-12})
    i_run_max = -pk.fun
    #: The ODE solver's own accuracy: rtol 1e-11 per step, accumulated over ~1e3 steps.
    ode_tol = 1e-8
    assert out["i_peak_run_a"][0] == pytest.approx(i_run_max, rel=ode_tol)
    assert out["winding_energy_j"][0] == pytest.approx(s3.y[3, -1], rel=ode_tol)
    assert out["t_stop_open_s"][0] - out["t_forward_s"][0] == pytest.approx(s2.t[-1],
                                                                            rel=ode_tol)
    assert out["winding_rise_k"][0] == pytest.approx(
        s3.y[3, -1] / m.winding_heat_capacity_j_per_k, rel=ode_tol)


def test_design_rules(board):
    base = reflex_batch(board)
    assert not (base["rule_pulse_short"][0] or base["rule_current"][0]
                or base["rule_heating"][0])
    # A 10 nF timing capacitor: the designed pulse (1.1 ms) ends long before the fingers
    # clear, but the comparator holds TRIG low while the object is held, so the override
    # lasts until the firmware's RESET, after the release: no rule is broken.
    short = reflex_batch(board, {"timer555.c_timing_f": 10e-9})
    assert short["pulse_end_s"][0] < short["t_release_s"][0] < short["override_end_s"][0]
    assert not short["rule_pulse_short"][0] and short["nan_reason"][0] == 0
    # A firmware that resets the 555 1 ms after sensing Q cuts the override short.
    cut = reflex_batch(board, {"brain.reset_delay_s": 1e-3})
    assert cut["rule_pulse_short"][0] and np.isnan(cut["t_release_s"][0])
    assert NAN_REASONS[int(cut["nan_reason"][0])].startswith("override_short")
    # A limit below the stall current at the overdrive supply, and a tiny heat capacity
    # (0.02 J/K: the ~3.4 J of the 0.1 s real override heat it by ~170 K).
    hot = reflex_batch(board, {"motor.current_limit_a": 1.0,
                               "motor.winding_heat_capacity_j_per_k": 0.02})
    assert hot["rule_current"][0] and hot["rule_heating"][0]


@pytest.mark.parametrize("reset_delay_s", [1e-3, 5e-3, 0.015, 0.02, 0.03, 0.1])
@pytest.mark.parametrize("c_timing_f", [1e-8, 2.2e-6])
def test_override_length_rule_agrees_with_the_race(board, reset_delay_s, c_timing_f):
    """The vectorised override end (the firmware's RESET after it senses Q) against the
    race on the engine: the rule fires exactly when the race warns, and the override ends
    where the engine's ``override.off`` says."""
    b = with_value(with_value(board, "brain.reset_delay_s", reset_delay_s),
                   "timer555.c_timing_f", c_timing_f)
    vec = reflex_batch(b)
    race = run_race(b, record=False)
    warned = any("override ended" in w for w in race.to_dict()["warnings"])
    assert bool(vec["rule_pulse_short"][0]) == warned
    if warned:
        off = race.reflex_run.events.first("override.off")
        # The engine's override.off marks Q crossing the bridge input's falling level; the
        # vector's end adds Q-bar's rise and the bridge's delay: a few µs.
        assert vec["override_end_s"][0] == pytest.approx(off.t_s, abs=20e-6)


def test_override_validation(board):
    with pytest.raises(ParameterError, match="motor.r_ohm"):
        reflex_batch(board, {"motor.r_ohm": np.array([16.0, -1.0])})
    with pytest.raises(ParameterError, match="nosuch"):
        reflex_batch(board, {"nosuch.field": 1.0})


def test_underdamped_motor_complex_modes(board):
    """A 0.5 H winding makes the [i, ω] modes complex (the engine then uses expm)."""
    b = with_value(with_value(board, "motor.l_h", 0.5), "scenario.duration_s", 5.0)
    m, g = b.motor, b.gripper
    j = m.j_kg_m2 + 2 * g.finger_mass_kg * (g.pinion_radius_m / m.gear_ratio) ** 2
    r = m.r_ohm + b.hbridge.r_on_ohm
    tr = -(r / m.l_h + m.b_n_m_s / j)
    det = r * m.b_n_m_s / (m.l_h * j) + m.k_v_s_per_rad**2 / (m.l_h * j)
    assert tr * tr / 4 - det < 0  # really complex
    vec = reflex_batch(b)
    for key, t_ref in _engine_times(b).items():
        np.testing.assert_allclose(vec[key][0], t_ref, rtol=TIME_REL_TOL, atol=0)
