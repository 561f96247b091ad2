"""``reflexsim tune``: closed-form potentiometer setting, confirmed on the behavioural engine."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from reflexsim.blocks import thermistor as ntc
from reflexsim.brain import firmware_constants
from reflexsim.cli import main
from reflexsim.params import ParameterError, with_value
from reflexsim.tuning import (
    pot_to_trip_c,
    reachable_trip_range_c,
    simulate_trip_c,
    trip_to_pot,
    tune,
)

#: Issue 6 acceptance: the tuned potentiometer, simulated, trips within 0.2 °C.
SIM_TRIP_TOL_K = 0.2
#: The closed form and its inverse are the same algebra; only float rounding separates them.
ROUNDTRIP_TOL_K = 1e-9

TEMPS_C = (20.0, 37.0, 55.0, 72.0, 90.0)


@pytest.mark.parametrize("trip_c", TEMPS_C)
def test_tuned_pot_trips_on_simulated_ramp(board, trip_c):
    res = tune(board, trip_temp_c=trip_c)
    assert res.simulated_trip_temp_c is not None
    assert abs(res.simulated_trip_temp_c - trip_c) < SIM_TRIP_TOL_K
    # The comparator trips after the crossing, never before it.
    assert res.simulated_trip_temp_c >= trip_c


@pytest.mark.parametrize("trip_c", (25.0, 80.0))
def test_tuning_accounts_for_offset_and_bias(board, trip_c):
    """A large offset and bias current: still on target (they are in the closed form)."""
    b = replace(board, comparator=replace(board.comparator, offset_v=20e-3,
                                          bias_current_a=250e-9))
    ratio = trip_to_pot(trip_c, b)
    tuned = with_value(b, "comparator.pot_ratio", ratio)
    sim = simulate_trip_c(tuned, trip_c)
    assert sim is not None and abs(sim - trip_c) < SIM_TRIP_TOL_K
    # Ignoring the offset would have missed by more than the tolerance.
    naive = pot_to_trip_c(ratio + 20e-3 / b.supply.logic_v, b)
    assert abs(naive - trip_c) > SIM_TRIP_TOL_K


def test_pot_ratio_inverse(board):
    for t in TEMPS_C:
        assert abs(pot_to_trip_c(trip_to_pot(t, board), board) - t) < ROUNDTRIP_TOL_K
    res = tune(board, pot_ratio=0.65, simulate_ramp=False)
    assert res.pot_ratio == 0.65
    assert res.v_ref_v == pytest.approx(0.65 * board.supply.logic_v, rel=1e-12)
    # The default board's own closed-form trip point.
    v_trip = 0.65 * board.supply.logic_v + board.comparator.offset_v
    v_model = ntc.divider_voltage_v(res.trip_temp_c, board.supply.logic_v,
                                    board.comparator.bias_current_a, board.thermistor)
    assert abs(float(v_model) - v_trip) < 1e-9


def test_adc_threshold_matches_firmware(board):
    res = tune(board, trip_temp_c=50.0, simulate_ramp=False)
    fw = firmware_constants(with_value(board, "brain.threshold_c", 50.0))
    assert res.adc_threshold == fw["code_hot_on"]
    # The code is the first one at or above the divider voltage: reached just above 50 °C,
    # within one ADC step (about 0.07 K here).
    assert 50.0 <= res.adc_threshold_temp_c < 50.0 + 0.2


def test_unreachable_trip_temperature_names_range(board):
    lo, hi = reachable_trip_range_c(board)
    assert lo > -273.15
    with pytest.raises(ParameterError, match="unreachable.*trips between"):
        trip_to_pot(lo - 5.0, board)
    b = replace(board, comparator=replace(board.comparator, offset_v=-40e-3))
    lo, hi = reachable_trip_range_c(b)
    assert hi < float("inf")
    with pytest.raises(ParameterError, match="trip_temp_c"):
        trip_to_pot(hi + 1.0, b)
    trip_to_pot(hi - 1.0, b)


def test_cli_json(capsys):
    assert main(["tune", "--trip-temp", "45", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("trip_temp_c", "v_ref_v", "pot_ratio", "adc_threshold",
                "simulated_trip_temp_c"):
        assert key in out
    assert abs(out["simulated_trip_temp_c"] - 45.0) < SIM_TRIP_TOL_K


def test_cli_unreachable_is_one_line_error(capsys):
    assert main(["tune", "--trip-temp", "-150"]) == 2
    err = capsys.readouterr().err
    assert "trips between" in err and len(err.strip().splitlines()) == 1
