"""Pain labels: a grasp of limited duration simulated on the board through the vector engine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import thermistor as ntc
from reflexsim.learn.pain import BOUNDARY_TOL_K, PainSensor, pain_batch, pain_boundary_c
from reflexsim.params import BoardParams, ParameterError, with_value
from reflexsim.simulation import simulate
from reflexsim.tuning import pot_to_trip_c, trip_to_pot

#: After the bead crosses the trip temperature the 555, FET and bridge switch within 200 µs
#: (the vector engine reports ≤ 90 µs with the comparator included on fast curves).
PROPAGATION_BOUND_S = 2e-4
#: The comparator integrates its overdrive charge q on the divider ramp first: t = √(2q/V̇)
#: on a linear ramp; the bead's ramp decelerates, which lengthens it by less than half here.
RAMP_DELAY_FACTOR = 1.5


def _board(trip_c: float, **over) -> BoardParams:
    b = BoardParams()
    for k, v in over.items():
        b = with_value(b, k, v)
    return with_value(b, "comparator.pot_ratio", trip_to_pot(trip_c, b))


@settings(max_examples=20, deadline=None)
@given(trip=st.floats(32.0, 85.0), grasp=st.floats(0.3, 6.0), tau=st.floats(0.3, 3.0),
       amb=st.floats(15.0, 30.0))
def test_boundary_is_the_first_order_bead_heating(trip, grasp, tau, amb):
    """Independent reference: the bead follows T_obj with the contact time constant from
    ambient, so a grasp of g hurts iff amb + (T_obj - amb)(1 - e^{-g/τ}) reaches the trip."""
    b = _board(trip, **{"thermal.tau_contact_s": tau, "scenario.ambient_c": amb})
    t_trip = pot_to_trip_c(b.comparator.pot_ratio, b)
    frac = -math.expm1(-grasp / tau)
    ref = amb + (t_trip - amb) / frac
    slope = (t_trip - amb) * math.exp(-grasp / tau) / (tau * frac * frac)  # |dT_b/dg|, K/s
    # Divider slope (V/K) and bead heating rate (K/s) at the trip at the end of the grasp.
    v = b.supply.logic_v
    dv = abs(ntc.divider_voltage_v(t_trip + 0.01, v, b.comparator.bias_current_a, b.thermistor)
             - ntc.divider_voltage_v(t_trip - 0.01, v, b.comparator.bias_current_a,
                                     b.thermistor)) / 0.02
    rate = (ref - t_trip) / tau
    delay = RAMP_DELAY_FACTOR * math.sqrt(2 * b.comparator.overdrive_charge_v_s / (dv * rate)) \
        + PROPAGATION_BOUND_S
    got = pain_boundary_c(b, grasp, hi_c=500.0)
    if ref > 499.0:
        return
    assert got == pytest.approx(ref, abs=BOUNDARY_TOL_K + slope * delay)


def test_thermal_lag_counts():
    b = BoardParams()
    t_trip = pot_to_trip_c(b.comparator.pot_ratio, b)
    short, long_ = pain_boundary_c(b, 0.5), pain_boundary_c(b, 5.0)
    assert short > long_ > t_trip  # a short grasp needs a hotter object
    s = PainSensor(b, grasp_s=0.5)
    assert s.pain([short - 1.0, short + 1.0]) == [False, True]


@pytest.mark.parametrize("trip", [40.0, 60.0])
def test_vector_pain_matches_the_engine_event_stream(trip):
    """Solver verification: the batch's verdict equals the scalar engine's ``reflex.fired``
    within the grasp (brain off: the MCU holds the grip), on both sides of the boundary."""
    b = _board(trip)
    sensor = PainSensor(b)
    edge = sensor.boundary_c()
    temps = [25.0, edge - 0.05, edge + 0.05, 90.0]
    for res in sensor.picks(temps):
        run = with_value(with_value(b, "scenario.object_temp_c", res.temp_c),
                         "scenario.duration_s", b.scenario.contact_s + sensor.grasp_s)
        ev = simulate(run, brain=False, record=False).events.first("reflex.fired")
        assert res.pain == (ev is not None)
        if res.pain:
            assert res.fired_s == pytest.approx(ev.t_s, rel=1e-9)


def test_batches_are_memoised_and_one_call_each():
    sensor = PainSensor()
    assert sensor.pain([60.0, 25.0, 60.0, 25.0]) == [True, False, True, False]
    assert sensor.pain([60.0, 80.0]) == [True, True]
    assert sensor.runs == 3 and sensor.batches == 2
    assert sensor(80.0) and not sensor(25.0)


def test_board_parameters_decide_the_label():
    numb = with_value(BoardParams(), "comparator.pot_ratio", 0.98)
    assert PainSensor(numb).pain([90.0]) == [False]
    assert pain_boundary_c(numb, hi_c=150.0) is None  # it trips near 185 °C
    hot_start = with_value(BoardParams(), "scenario.ambient_c", 45.0)  # above the trip already
    assert pain_boundary_c(hot_start) == 45.0


def test_bad_grasp_names_parameter():
    with pytest.raises(ParameterError, match="grasp_s"):
        PainSensor(grasp_s=0.0)
    with pytest.raises(ParameterError, match="grasp_s"):
        pain_batch(BoardParams(), [50.0], float("nan"))
    assert pain_batch(BoardParams(), np.zeros(0))[0].size == 0
