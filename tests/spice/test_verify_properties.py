"""Solver verification over the valid parameter space (hypothesis), not only at the defaults.

Each example draws a whole board (thresholds, thermistor, 555 network and supply, FET, bridge
style and supply, motor, scenario: trips and non-trips) and runs every check in real ngspice:
each one passes, or does not apply with the agreement of both simulators (its reason names
both sides' figures), never fails. A verify run takes seconds, so the examples are few.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from reflexsim.params import BoardParams, ParameterError, check_runnable, with_value
from reflexsim.spice.checks import status_of
from reflexsim.spice.verification import run_verification

pytestmark = pytest.mark.slow

#: Lowest winding resistance drawn (ohm): at the highest supply drawn (30 V) a 5 ohm motor
#: stalls at 5.5 A, 1.5 times the DRV8871's 3.6 A current limit (the L298 peaks at 3 A), so
#: below it the bridge's own current limit, which neither model has, would decide. The
#: brake's diode conducts from about 5 ohm (L298) and 20 ohm (DRV8871) at 30 V, inside the
#: range.
ROHM_FLOOR = 5.0

#: Found below the floor: braked, this winding's speed reaches zero with k i 16 times the
#: Coulomb friction, so the shaft turns back (the motor reference had it stick there: current
#: and speed NRMS 5.5e-3 and 7.6e-3 against ngspice, tolerance 2e-3).
UNDERDAMPED = {"motor.r_ohm": 2.5, "motor.k_v_s_per_rad": 6e-3, "motor.l_h": 1.5e-3,
               "supply.motor_v": 23.4, "motor.gear_ratio": 144.5}

#: The lead's report: a 47 kOhm bead whose Beta form never trips at 80 degC.
LEAD_CASE = {"comparator.pot_ratio": 0.7, "thermistor.r25_ohm": 47e3,
             "scenario.object_temp_c": 80.0, "timer555.c_timing_f": 2.2e-6}


def _board(values: dict) -> BoardParams:
    board = BoardParams()
    for name, v in values.items():
        board = with_value(board, name, v)
    return check_runnable(board)


@st.composite
def boards(draw):
    """A valid board drawn broadly over every part the netlists take."""
    v = {
        "hbridge.style": draw(st.sampled_from(["mosfet", "l298"])),
        "supply.motor_v": draw(st.floats(8.0, 30.0)),
        "supply.logic_v": draw(st.floats(4.5, 5.5)),
        "comparator.pot_ratio": draw(st.floats(0.55, 0.75)),
        "comparator.hysteresis_v": draw(st.floats(0.005, 0.05)),
        "comparator.pullup_ohm": 10 ** draw(st.floats(3.3, 4.7)),
        "comparator.load_c_f": 10 ** draw(st.floats(-10.7, -9.3)),
        "thermistor.model": draw(st.sampled_from(["beta", "steinhart-hart"])),
        "thermistor.r25_ohm": 10 ** draw(st.floats(3.5, 5.0)),
        "thermistor.beta_k": draw(st.floats(3000.0, 4500.0)),
        "thermistor.r_fixed_ohm": 10 ** draw(st.floats(3.5, 5.0)),
        "timer555.r_timing_ohm": 10 ** draw(st.floats(4.0, 6.0)),
        "timer555.c_timing_f": 10 ** draw(st.floats(-7.0, -5.5)),
        "timer555.supply_v": draw(st.floats(4.5, 12.0)),
        "timer555.t_rise_s": 10 ** draw(st.floats(-7.5, -6.5)),
        "timer555.t_fall_s": 10 ** draw(st.floats(-7.5, -6.5)),
        "fet.vgs_th_v": draw(st.floats(1.0, 2.5)),
        "fet.rds_on_ref_ohm": draw(st.floats(0.5, 5.0)),
        "fet.pullup_ohm": 10 ** draw(st.floats(3.0, 5.0)),
        "fet.load_c_f": 10 ** draw(st.floats(-11.0, -9.5)),
        # from ROHM_FLOOR: the brake's diode conducts on either style in the lower part
        "motor.r_ohm": draw(st.floats(ROHM_FLOOR, 40.0)),
        "motor.l_h": 10 ** draw(st.floats(-3.5, -2.5)),
        "motor.k_v_s_per_rad": draw(st.floats(0.002, 0.006)),
        "motor.gear_ratio": draw(st.floats(30.0, 150.0)),
        "thermal.tau_contact_s": draw(st.floats(0.3, 2.0)),
        "scenario.ambient_c": draw(st.floats(0.0, 30.0)),
        "scenario.object_temp_c": draw(st.floats(30.0, 150.0)),
        "scenario.contact_s": draw(st.floats(0.0, 0.5)),
    }
    try:
        board = _board(v)
    except ParameterError:
        assume(False)
        raise  # unreachable: assume(False) raises
    return board


def _brake_above_diode(board: BoardParams) -> bool:
    """The braking switch's drop passes the free-wheel diode's forward voltage at the
    largest current the bridge can carry: the diode conducts beside the switch."""
    hp, mp = board.hbridge, board.motor
    r_sw = hp.r_on_ohm if hp.style == "mosfet" else hp.r_sat_ohm
    i_max = board.supply.motor_v / (mp.r_ohm + r_sw)
    return i_max * r_sw / 2.0 > hp.v_diode_v


def _assert_verified(report) -> None:
    bad = [f"{c.block}: {c.metric}: {c.behavioural:.6g} vs {c.spice:.6g} (error {c.error:.3g}, "
           f"tolerance {c.tolerance:g})" for c in report.checks if status_of(c) == "fail"]
    assert bad == [], "\n".join(bad)
    for c in report.checks:
        if status_of(c) == "n/a":
            # not applicable: both sides computed their own figure, and say why
            assert c.na_reason and ("ngspice" in c.na_reason or "neither" in c.na_reason)
            assert not c.passed
    assert report.all_pass


# No shrinking: one verify run takes seconds, shrinking a failure would take many minutes;
# the failing board is printed whole, and pinned with @example once fixed.
@settings(max_examples=3, deadline=None, derandomize=True,
          phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(board=boards())
def test_verify_passes_or_agrees_it_cannot_apply(board):
    report = run_verification(board)
    _assert_verified(report)
    assert len(report.checks) == 37


def test_the_lead_case_reports_the_non_trip_with_both_sides():
    """The lead's report (issue): the Beta bead never trips at 80 degC; it was 31/37 with
    nan/inf FAILs, and must be n/a with both simulators' settled temperatures."""
    board = _board(LEAD_CASE)
    report = run_verification(board, blocks=("divider", "board"))
    d = {c.metric: c for c in report.checks}
    beta = d["contact to trip level (beta)"]  # was inf vs nan, FAIL
    assert status_of(beta) == "n/a" and "neither reaches the trip level" in beta.na_reason
    assert status_of(d["contact to trip level (steinhart-hart)"]) == "pass"
    trip = d["contact to comparator trip"]
    assert status_of(trip) == "n/a" and "neither trips" in trip.na_reason
    # both sides' bead temperatures agree with each other and stay below the trip level
    assert math.isclose(trip.behavioural, trip.spice, rel_tol=1e-3)
    assert trip.to_dict()["status"] == "n/a" and trip.to_dict()["reason"] == trip.na_reason
    assert status_of(d["finger gap waveform NRMS"]) == "pass"
    _assert_verified(report)


@pytest.mark.parametrize("values", [
    # found by the property test: a 5.5 ohm motor at 30 V on the L298 brakes ~3 A, whose
    # 0.5 ohm half-bridge drop passes the 0.8 V diode (was 0.8 % off, tolerance 0.1 %)
    {"hbridge.style": "l298", "supply.motor_v": 30.0, "motor.r_ohm": 5.5, "motor.l_h": 1.5e-3},
    # the case: 8 ohm on the DRV8871 at 30 V (was 2.15e-3, tolerance 1e-3)
    {"motor.r_ohm": 8.0, "motor.gear_ratio": 50.0, "timer555.supply_v": 12.0},
])
def test_the_brake_follows_the_diode(values):
    """Where the brake's diode conducts beside the switch, the behavioural bridge follows it
    (the pieces of :func:`reflexsim.blocks.hbridge.drive_segments`): the PWM mean current
    and every bridge check agree with ngspice on both styles."""
    from reflexsim.spice.verification import _hbridge

    board = _board(values)
    assert _brake_above_diode(board)
    checks, _ = _hbridge(board)
    assert len(checks) == 8
    bad = [f"{c.metric}: {c.error:.3g} (tolerance {c.tolerance:g})" for c in checks
           if not c.passed]
    assert bad == []


@pytest.mark.parametrize("values", [UNDERDAMPED, {}])
def test_the_braked_motor_turns_back_or_sticks_as_its_torque_says(values):
    """The motor reference follows the braked shaft through rest and back while the winding's
    torque passes the friction, and agrees with ngspice; at the defaults it sticks at once."""
    from reflexsim.blocks.gripper import shaft_coulomb_n_m
    from reflexsim.spice.stimuli import motor_schedule
    from reflexsim.spice.verification import _motor, _motor_reference

    board = _board(values)
    s = motor_schedule(board)
    t, x = _motor_reference(board, s["tb_t_on"], s["tb_t_off"], s["tb_stop"])
    braked = t > s["tb_t_off"]
    turns_back = bool(np.any(x[1][braked] < 0.0))
    assert turns_back == (values == UNDERDAMPED)
    if turns_back:  # it turned back because k i passed the friction where it came to rest
        first_rest = np.flatnonzero(braked & (x[1] <= 0.0))[0]
        tc = shaft_coulomb_n_m(board.gripper, board.motor)
        assert abs(board.motor.k_v_s_per_rad * x[0][first_rest]) > tc
    checks, _ = _motor(board)
    bad = [f"{c.metric}: {c.error:.3g} (tolerance {c.tolerance:g})" for c in checks
           if not c.passed]
    assert bad == []
