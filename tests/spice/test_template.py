"""Templating: only finite numbers reach a netlist (property tests on the rejection)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.params import BoardParams, with_value
from reflexsim.spice.template import format_number, netlist_params, render
from reflexsim.validation import ParameterError

NOT_NUMBERS = st.one_of(
    st.text(), st.none(), st.booleans(), st.binary(), st.lists(st.floats()),
    st.sampled_from([math.nan, math.inf, -math.inf, "1\n.control\nshell touch /tmp/x\n.endc",
                     "1 $ comment", "{1}", "1;shell ls", b"1"]),
)


@settings(max_examples=200, deadline=None)
@given(value=NOT_NUMBERS)
def test_anything_but_a_finite_number_is_rejected(value):
    with pytest.raises(ParameterError):
        render("ne555", BoardParams(), {"tb_stop": value})


@settings(max_examples=200, deadline=None)
@given(value=st.floats(allow_nan=False, allow_infinity=False) | st.integers(-10**6, 10**6))
def test_finite_numbers_render_as_plain_numerals(value):
    text = format_number("tb_stop", value)
    assert float(text) == float(value)
    assert set(text) <= set("0123456789.e-+inf") and "inf" not in text and "nan" not in text
    out = render("ne555", BoardParams(), {"tb_stop": value})
    assert netlist_params(out)["tb_stop"] == text


@settings(max_examples=100, deadline=None)
@given(name=st.text(min_size=1, max_size=30))
def test_override_names_must_be_declared(name):
    declared = netlist_params(render("ne555"))
    if name in declared:
        return
    with pytest.raises(ParameterError):
        render("ne555", BoardParams(), {name: 1.0})


def test_board_values_reach_the_netlist():
    b = with_value(BoardParams(), "timer555.r_timing_ohm", 47e3)
    b = with_value(b, "hbridge.style", "l298")
    assert netlist_params(render("ne555", b))["timer555_r_timing_ohm"] == "47000.0"
    assert netlist_params(render("hbridge", b))["hbridge_style"] == "1.0"
    # includes are inlined: the text names no path and runs from any working directory
    text = render("ne555", b)
    assert ".include" not in text.lower() and "* begin lib/ne555.sub" in text
    assert "/netlists" not in text


def test_unknown_netlist_is_a_parameter_error():
    with pytest.raises(ParameterError, match="shipped"):
        render("no_such_part")


@settings(max_examples=100, deadline=None, derandomize=True, database=None)
@given(value=st.integers(min_value=2**1024, max_value=10**600).map(lambda v: v * (-1) ** v))
def test_integers_beyond_the_float_range_are_a_parameter_error(value):
    """Round 3 audit. Before: ``float(10**400)`` escaped as an OverflowError."""
    with pytest.raises(ParameterError, match="finite numbers"):
        render("ne555", BoardParams(), {"tb_stop": value})
