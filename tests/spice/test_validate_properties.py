"""``validate`` over the valid parameter space (hypothesis): the circuit's values (555 R, C
and supply, the bridge's supply and load, the divider around the thermistor) are the
user's; another thermistor and gearmotor are drawn too (their checks then run with the
reference part's own values, and say so). Every check passes, or does not apply with a
reason."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, Phase, assume, example, given, settings
from hypothesis import strategies as st

from reflexsim.params import BoardParams, ParameterError, check_runnable, with_value
from reflexsim.spice.checks import status_of
from reflexsim.spice.validate import REFERENCE_PARTS, run_validation

#: Largest override current drawn (A): the L298's DC rating per channel (2 A; its 2.5 A and
#: 3 A hold for 10 ms and 100 us on-times, and the override lasts the 555's ~0.24 s pulse).
#: The references are the parts within their ratings: a lower winding resistance at the
#: drawn supply would stall above it (the 2.8 A case below is pinned on its own).
I_DC_A = 2.0


def board_with(values: dict) -> BoardParams:
    """The default board with ``values`` (dotted field names) set."""
    board = BoardParams()
    for name, x in values.items():
        board = with_value(board, name, x)
    return board


@st.composite
def boards(draw):
    """A valid board: circuit values and part parameters drawn broadly."""
    v = {
        "hbridge.style": draw(st.sampled_from(["mosfet", "l298"])),
        "supply.motor_v": draw(st.floats(12.0, 36.0)),
        # down to the load whose stall current is the L298's DC rating (I_DC_A, assumed
        # below); 6 ohm is that load at the lowest supply drawn
        "motor.r_ohm": draw(st.floats(12.0 / I_DC_A, 40.0)),
        "motor.l_h": 10 ** draw(st.floats(-3.5, -2.5)),
        "timer555.r_timing_ohm": 10 ** draw(st.floats(4.0, 6.0)),
        "timer555.c_timing_f": 10 ** draw(st.floats(-7.0, -5.5)),
        "timer555.supply_v": draw(st.floats(4.5, 16.0)),
        "comparator.pot_ratio": draw(st.floats(0.55, 0.75)),
        "thermistor.r_fixed_ohm": 10 ** draw(st.floats(3.5, 4.5)),
        "thermistor.model": draw(st.sampled_from(["beta", "steinhart-hart"])),
        # another thermistor, another gearmotor: the table and the figures belong to one
        # part, whose own values are used instead (the rows say so)
        "thermistor.r25_ohm": 10 ** draw(st.floats(3.5, 5.0)),
        "thermistor.beta_k": draw(st.floats(3000.0, 4500.0)),
        "motor.gear_ratio": draw(st.floats(30.0, 150.0)),
    }
    assume(v["supply.motor_v"] / v["motor.r_ohm"] <= I_DC_A)
    board = BoardParams()
    try:
        for name, x in v.items():
            board = with_value(board, name, x)
        return check_runnable(board)
    except ParameterError:
        assume(False)
        raise  # unreachable


@settings(max_examples=2, deadline=None, derandomize=True,
          phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(board=boards())
def test_validate_passes_or_says_why_not(board):
    report = run_validation(board)
    bad = [f"{c.part}: {c.metric}: {c.behavioural:.6g} vs {c.value_ref:.6g} ({c.error:+.3g} "
           f"{c.unit}, tolerance {c.tolerance:g})" for c in report.checks
           if status_of(c) == "fail"]
    assert bad == [], "\n".join(bad)
    assert report.all_pass
    for c in report.checks:
        if status_of(c) == "n/a":
            assert c.na_reason
        # a row that ran with a reference part's own parameters names them
        if c.validated_with is not None:
            assert REFERENCE_PARTS[c.part][3] in c.validated_with


@pytest.mark.parametrize("r, c", [(127358.54261479144, 1.2001715980713582e-07),
                                  (561447.9226621535, 1.941507336985182e-06)])
def test_the_device_555_does_not_ring_at_an_unlucky_rc(r, c):
    """Found by the property test: at these R, C and 9 V the transistor-level 555's first
    step choice rang at its flip-flop's switch (trapezoidal: an 11.6 % longer pulse; gear:
    an output stuck high). The run is refined until self-consistent: the width is the RC's
    (1.0986 R C within the part's 3 % initial accuracy)."""
    from reflexsim.spice import devices

    width, tr = devices.ne555_pulse(devices.shipped_reference("ne555"), 9.0, r, c)
    assert abs(width / (1.0986 * r * c) - 1.0) < 0.03


#: Found by the property test: a 9 ohm motor at 27.8 V on the L298 coasted to zero 5.25 %
#: sooner in the model than in the discrete bridge (tolerance 5 %). Not a turn-off delay
#: alone: 2.9 % of it was the drive current's own error (the L298 drop law gives 3.9 % less
#: current than the discrete bridge at 2.8 A, within the current row's 5 %), counted again
#: because the model's coast started from the model's current; from the reference's
#: current the coast law is 2.5 % short (the discrete L298's outputs swing ~2.4 us after
#: the input, the model's propagation delay is 1 us).
KNOWN_L298_COAST = {"hbridge.style": "l298", "supply.motor_v": 27.81695846645185,
                    "motor.r_ohm": 9.0, "motor.l_h": 0.0004959721576638659}


def test_l298_coast_at_a_low_ohm_load():
    board = board_with(KNOWN_L298_COAST)
    report = run_validation(board, parts=["hbridge"])
    assert report.all_pass
    rows = {c.metric: c for c in report.checks}
    coast = rows["l298: coast command to zero current (s)"]
    # the coast law alone: well inside the tolerance now, and still shorter than the device
    assert -3.0 < coast.error < 0.0
    assert status_of(rows["l298: override current into the winding (A)"]) == "pass"


#: Found while widening the draws (both inside the old 12-40 ohm range too, missed by its
#: two examples): (a) a short coast, 36 V into 18 ohm and 0.32 mH (a 12 us coast), once
#: +5.75 % (MOSFET) and -5.12 % (L298) with one 1 us delay for both styles: the discrete
#: MOSFET bridge's gate drivers are ideal logic (no propagation delay), so its coast is now
#: timed from its outputs' switching; the L298 model's delay is ST's T1 (1.5 us) against the
#: discrete Darlingtons' own storage times. (b) the L298 at 12 V into 35 ohm (0.34 A): the
#: drop law fitted at 1 A gave 1.54 V where the Darlingtons drop ~2 V: +5.9 % current at
#: 12 V, closed by the drop's low-current floor (``hbridge.v_floor_v``, see below).
SHORT_COAST = {"supply.motor_v": 36.0, "motor.r_ohm": 18.0, "motor.l_h": 3.16e-4}
L298_LOW_CURRENT = {"hbridge.style": "l298", "supply.motor_v": 12.0, "motor.r_ohm": 35.0,
                    "motor.l_h": 1e-3}
#: The floor's error there (%): its 2.0 V against the discrete Darlingtons' 2.08 V at 0.28 A
#: is 0.08 V of the 10 V across the winding, +0.85 %; 1.5 % bounds it (the affine law alone
#: was +5.9 %).
FLOOR_CURRENT_ERR_PCT = 1.5


def test_short_coast_both_styles():
    """The short coast's rows pass with margin: the MOSFET's coast law from the outputs'
    switching within 1 % (the diodes' V_F law against the model's fixed 0.8 V), the L298's
    from the command within 2 % (its T1 delay against the discrete Darlingtons' storage)."""
    board = board_with(SHORT_COAST)
    report = run_validation(board, parts=["hbridge"])
    assert report.all_pass
    rows = {c.metric: c for c in report.checks}
    assert abs(rows["mosfet: coast, outputs switched to zero current (s)"].error) < 1.0
    assert abs(rows["l298: coast command to zero current (s)"].error) < 2.0


def test_l298_low_current_floor():
    """Was a strict xfail (the affine drop, +5.9 % current): with the floor the L298's current
    at 12 V into 35 ohm is within FLOOR_CURRENT_ERR_PCT of the discrete bridge's, from the
    floor piece (below the knee: the model's current is (V_s - V_floor) / R exactly)."""
    from reflexsim.blocks import hbridge as hb

    board = board_with(L298_LOW_CURRENT)
    assert board.supply.motor_v / board.motor.r_ohm < hb.l298_knee_current_a(board.hbridge)
    report = run_validation(board, parts=["hbridge"])
    assert report.all_pass
    row = {c.metric: c for c in report.checks}["l298: override current into the winding (A)"]
    assert row.behavioural == (12.0 - board.hbridge.v_floor_v) / 35.0
    assert 0.0 < row.error < FLOOR_CURRENT_ERR_PCT


#: The L298's supply range the current row is held to here (V): from 12 V (below it the
#: current row's 5 % no longer stands for a 0.7 V drop error, its justification: at 4.5 V
#: into 200 ohm the discrete Darlingtons' 1.86 V at 13 mA is -5.5 %) to the L298's 46 V.
L298_SUPPLY_V = (12.0, 46.0)
#: Winding currents drawn (A): from 20 mA, far below the knee, to the L298's DC rating.
L298_CURRENT_A = (0.02, I_DC_A)


@settings(max_examples=4, deadline=None, derandomize=True,
          phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.too_slow])
@given(vs=st.floats(*L298_SUPPLY_V), log_i=st.floats(math.log10(L298_CURRENT_A[0]),
                                                      math.log10(L298_CURRENT_A[1])),
       log_l=st.floats(-3.5, -2.5))
@example(vs=12.0, log_i=math.log10(12.0 / 35.0), log_l=-3.0)   # the floor, 0.29 A
@example(vs=36.0, log_i=math.log10(2.0), log_l=-3.0)           # the affine law, 1.9 A
def test_l298_current_row_passes_at_low_and_high_current(vs, log_i, log_l):
    """validate's L298 current and drop rows pass over the L298's supply and load range, on
    the floor piece (below the knee) as on the affine one (above it)."""
    board = board_with({"hbridge.style": "l298", "supply.motor_v": vs,
                        "motor.r_ohm": vs / 10 ** log_i, "motor.l_h": 10 ** log_l})
    rows = {c.metric: c for c in run_validation(board, parts=["hbridge"]).checks
            if c.metric.startswith("l298:")}
    current = rows["l298: override current into the winding (A)"]
    drop = next(c for m, c in rows.items() if m.startswith("l298: total drop"))
    assert status_of(current) == "pass", (current.behavioural, current.value_ref)
    assert status_of(drop) == "pass", (drop.behavioural, drop.value_ref)


def test_a_style_outside_its_supply_range_does_not_apply():
    """An L298 board at 4.5 V: the DRV8871-style MOSFET bridge needs 6.5-45 V, so its rows
    say why they do not apply instead of failing (they ran it at 4.5 V before)."""
    board = board_with({"hbridge.style": "l298", "supply.motor_v": 4.5, "motor.r_ohm": 100.0})
    rows = [c for c in run_validation(board, parts=["hbridge"]).checks
            if c.metric.startswith("mosfet:")]
    assert len(rows) == 3
    for c in rows:
        assert status_of(c) == "n/a" and "6.5-45 V" in (c.na_reason or ""), c
