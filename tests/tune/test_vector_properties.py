"""The vectorised reflex path against the scalar engine away from the defaults: hypothesis
draws boards over the parts a Monte Carlo varies (each within ±10-20 % of its default, the
potentiometer over its useful span), one variant each, and the event times must agree to
the same tolerance as the fixed table of ``test_vector.py``."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from reflexsim.params import BoardParams, with_value
from reflexsim.simulation import simulate
from reflexsim.vector import reflex_batch

#: As in test_vector.py: both sides solve the same closed forms to double precision; the
#: drain's ~30 ns numeric turn-on (LSODA at rtol 1e-9 against RK4) moves a 0.7 s event by
#: far less than 1e-15 s; 1e-12 leaves three orders of magnitude for the chain's rounding.
TIME_REL_TOL = 1e-12
EVENTS = {"t_trip_s": "comparator.trip", "t_fire_s": "monostable.fire",
          "t_forward_s": "reflex.fired", "t_release_s": "release.clear",
          "t_stop_open_s": "motor.stall"}
BOARD = BoardParams()


def _around(field: str, rel: float):
    sec, name = field.split(".")
    x0 = getattr(getattr(BOARD, sec), name)
    return st.floats(x0 * (1 - rel), x0 * (1 + rel))


FIELDS = {
    "thermistor.r25_ohm": _around("thermistor.r25_ohm", 0.1),
    "thermistor.beta_k": _around("thermistor.beta_k", 0.05),
    "thermistor.r_fixed_ohm": _around("thermistor.r_fixed_ohm", 0.1),
    "comparator.offset_v": st.floats(-5e-3, 5e-3),
    "comparator.pot_ratio": st.floats(0.60, 0.70),
    "timer555.r_timing_ohm": _around("timer555.r_timing_ohm", 0.2),
    "timer555.c_timing_f": _around("timer555.c_timing_f", 0.2),
    "motor.k_v_s_per_rad": _around("motor.k_v_s_per_rad", 0.2),
    "motor.r_ohm": _around("motor.r_ohm", 0.2),
    "scenario.object_temp_c": st.floats(50.0, 90.0),
}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.fixed_dictionaries(FIELDS))
def test_vector_matches_engine_on_random_boards(values):
    b = BOARD
    for name, v in values.items():
        b = with_value(b, name, v)
    ev = simulate(b, brain=False, record=False).events
    ref = {k: (np.nan if ev.first(kind) is None else ev.first(kind).t_s)
           for k, kind in EVENTS.items()}
    assume(np.isfinite(ref["t_release_s"]))  # the comparison is about releasing boards
    vec = reflex_batch(BOARD, {k: np.array([v]) for k, v in values.items()}, brain=False)
    for key, t_ref in ref.items():
        np.testing.assert_allclose(vec[key][0], t_ref, rtol=TIME_REL_TOL, atol=0,
                                   err_msg=key)


#: Lowest winding resistance drawn (ohm): a 2 ohm motor at 30 V stalls at about 12 A, far
#: beyond either bridge style's peak rating; from about 5 ohm (L298) and 20 ohm (DRV8871) the
#: brake's free-wheel diode conducts (both sides here solve the same equations).
ROHM_FLOOR = 2.0


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(style=st.sampled_from(["mosfet", "l298"]),
       r_ohm=st.floats(ROHM_FLOOR, 16.0), motor_v=st.floats(12.0, 30.0),
       object_temp_c=st.floats(50.0, 90.0))
def test_vector_matches_engine_on_low_ohm_motors(style, r_ohm, motor_v, object_temp_c):
    """Low-ohm motors on either bridge, where the engine's brake follows its diode: the
    vectorised reflex path still gives the engine's event times (the reflex drives the
    bridge forward from rest, so no brake comes before the release)."""
    b = with_value(with_value(BOARD, "motor.r_ohm", r_ohm), "supply.motor_v", motor_v)
    b = with_value(with_value(b, "hbridge.style", style), "scenario.object_temp_c",
                   object_temp_c)
    ev = simulate(b, brain=False, record=False).events
    ref = {k: (np.nan if ev.first(kind) is None else ev.first(kind).t_s)
           for k, kind in EVENTS.items()}
    assume(np.isfinite(ref["t_release_s"]))
    vec = reflex_batch(b, brain=False)
    for key, t_ref in ref.items():
        np.testing.assert_allclose(vec[key][0], t_ref, rtol=TIME_REL_TOL, atol=0,
                                   err_msg=key)
