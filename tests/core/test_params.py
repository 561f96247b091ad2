"""Parameter validation, TOML round trip and error messages."""

from __future__ import annotations

import math
from dataclasses import fields

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reflexsim.params import (
    BoardParams,
    ParameterError,
    dump_toml,
    from_dict,
    load_toml,
    with_value,
)
from reflexsim.validation import spec_of

NUMERIC_FIELDS = [
    (section.name, f.name, spec_of(f))
    for section in fields(BoardParams)
    for f in fields(section.default_factory())
    if spec_of(f).kind in ("float", "int")
]


def test_defaults_are_valid_and_round_trip_through_toml(tmp_path):
    board = BoardParams()
    path = tmp_path / "board.toml"
    path.write_text(dump_toml(board))
    assert load_toml(path) == board


@pytest.mark.parametrize("section,name,spec", NUMERIC_FIELDS,
                         ids=[f"{s}.{n}" for s, n, _ in NUMERIC_FIELDS])
def test_every_numeric_field_rejects_nan_and_out_of_range(section, name, spec):
    with pytest.raises(ParameterError) as exc:
        from_dict({section: {name: math.nan}})
    assert f"{section}.{name}" in str(exc.value)
    if math.isfinite(spec.hi):
        with pytest.raises(ParameterError) as exc:
            from_dict({section: {name: spec.hi * 2 + 1}})
        msg = str(exc.value)
        assert f"{section}.{name}" in msg and spec.unit in msg and "range" in msg
    if math.isfinite(spec.lo):
        with pytest.raises(ParameterError):
            from_dict({section: {name: spec.lo - abs(spec.lo) - 1}})


@pytest.mark.parametrize("data,fragment", [
    ({"thermistor": {"r25_ohm": -5.0}}, "thermistor.r25_ohm"),
    ({"timer555": {"c_timing_f": 0.0}}, "timer555.c_timing_f"),
    ({"timer555": {"supply_v": 3.3}}, "[4.5, 16] V"),
    ({"brain": {"drive_duty": 1.5}}, "brain.drive_duty"),
    ({"scenario": {"object_temp_c": -300.0}}, "(-273.15, 500] degC"),
    ({"comparator": {"pot_ratio": 0.999, "offset_v": 0.04}}, "outside the supply"),
    ({"hbridge": {"style": "mosfet"}, "supply": {"motor_v": 46.0}}, "[6.5, 45] V"),
    ({"thermistor": {"model": "linear"}}, "one of 'beta', 'steinhart-hart'"),
    ({"brain": {"averaging": 2.5}}, "whole number"),
    ({"thermal": {"self_heating": 1}}, "boolean"),
], ids=["negative-resistance", "zero-capacitance", "555-supply", "pwm-duty",
        "below-absolute-zero", "reference-outside-supply", "bridge-supply", "bad-choice",
        "fractional-int", "bool-type"])
def test_bad_values_name_field_unit_and_range(data, fragment):
    with pytest.raises(ParameterError) as exc:
        from_dict(data)
    assert fragment in str(exc.value)


def test_unknown_keys_and_tables_are_errors(tmp_path):
    with pytest.raises(ParameterError, match="unknown parameter"):
        from_dict({"thermistor": {"r25": 10e3}})
    with pytest.raises(ParameterError, match="unknown table"):
        from_dict({"thermistors": {}})
    bad = tmp_path / "bad.toml"
    bad.write_text("[thermistor\nr25_ohm = 1")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_toml(bad)


def test_toml_integers_are_accepted_for_float_fields():
    assert from_dict({"thermistor": {"r25_ohm": 4700}}).thermistor.r25_ohm == 4700.0


@given(st.floats(min_value=0.01, max_value=0.99))
def test_with_value_sets_a_validated_field(ratio):
    board = with_value(BoardParams(), "comparator.pot_ratio", ratio)
    assert board.comparator.pot_ratio == ratio


@given(st.text(max_size=30))
def test_toml_parser_never_crashes_on_garbage(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("toml") / "x.toml"
    path.write_text(text)
    try:
        load_toml(path)
    except ParameterError:
        pass  # the only acceptable failure: a one-line parameter error


# ------------------------------------------------------------------ hardening (issue 14)
@pytest.mark.parametrize("dotted,value,fragment", [
    ("brain.open_time_s", 65.536, "[0.001, 60] s"),      # open_ms is a uint16_t, SET 1..60000
    ("brain.open_time_s", 0.0004, "[0.001, 60] s"),      # rounds to 0 ms: not representable
    ("brain.threshold_c", 150.01, "[-40, 150] degC"),
    ("brain.averaging", 65, "[1, 64] samples"),          # 65 * 1023 overflows the uint16_t sum
    ("brain.conversion_s", 2e-3, "sample_period_s"),     # one sample's work beyond its period
    ("brain.input_fall_v", 2.9, "input_rise_v"),         # a Schmitt input falls lower
    ("thermistor.r25_ohm", 10**400, "401-digit integer"),
], ids=["open-65536ms", "open-0ms", "threshold", "averaging", "slow-loop", "fall>rise",
        "400-digits"])
def test_firmware_ranges_and_cross_field_rules(dotted, value, fragment):
    with pytest.raises(ParameterError) as exc:
        with_value(BoardParams(), dotted, value)
    assert fragment in str(exc.value) and "\n" not in str(exc.value)


@given(st.floats(1e-3, 60.0))
def test_every_open_time_in_range_fits_the_firmware(open_s):
    from reflexsim.params import FIRMWARE_LIMITS

    b = with_value(BoardParams(), "brain.open_time_s", open_s)
    lo, hi = FIRMWARE_LIMITS["open_ms"]
    assert lo <= round(b.brain.open_time_s * 1e3) <= hi


def test_ambient_above_trip_level_is_refused_for_runs_only():
    from reflexsim.params import check_runnable

    hot_room = with_value(BoardParams(), "scenario.ambient_c", 45.0)  # a valid board...
    with pytest.raises(ParameterError, match="fire at rest"):
        check_runnable(hot_room)                                       # ...but not a race
    assert check_runnable(BoardParams()) == BoardParams()


@pytest.mark.parametrize("kind", ["dir", "fifo", "latin1", "big"])
def test_parameter_file_that_is_not_a_toml_file(tmp_path, kind):
    import os

    from reflexsim.params import TOML_MAX_BYTES

    p = tmp_path / "x.toml"
    if kind == "dir":
        p.mkdir()
    elif kind == "fifo":
        os.mkfifo(p)                     # opening it would wait for a writer for ever
    elif kind == "latin1":
        p.write_bytes(b"# caf\xe9\n")
    else:
        p.write_bytes(b"#" * (TOML_MAX_BYTES + 1))
    with pytest.raises(ParameterError) as exc:
        load_toml(p)
    assert str(p) in str(exc.value)
