"""The bridge's switching delay per style (:func:`reflexsim.blocks.hbridge.propagation_delay_s`):
the engine and the vectorised race (Monte Carlo) both use the style's own field, and a change
of it moves the reflex's drive by exactly that much."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import hbridge as hb
from reflexsim.params import BoardParams, with_value
from reflexsim.race import run_race
from reflexsim.vector import reflex_batch

#: Event times are sums of a few float64 terms near 0.74 s: agreement to 1 ns is exact
#: arithmetic, far below the ~1 us delays compared.
EXACT_S = 1e-9

#: The field each style's delay comes from.
FIELD = {"mosfet": "hbridge.t_prop_s", "l298": "hbridge.l298_t_prop_s"}


def test_each_style_has_its_datasheet_delay():
    # DRV8871-class ~1 us; ST's L298 T1 (source turn-off delay) 1.5 us typ
    assert hb.propagation_delay_s(hb.HBridgeParams()) == 1e-6
    assert hb.propagation_delay_s(hb.HBridgeParams(style="l298")) == 1.5e-6


def _drive_s(style: str, name: str, value: float) -> tuple[float, float]:
    board = with_value(with_value(BoardParams(), "hbridge.style", style), name, value)
    d = run_race(board, record=False).to_dict()
    return d["reflex"]["drive_s"], d["reflex"]["trip_s"]


@settings(max_examples=4, deadline=None, derandomize=True)
@given(style=st.sampled_from(["mosfet", "l298"]), delay=st.floats(0.1e-6, 5e-6))
def test_the_style_field_moves_the_drive(style, delay):
    """The reflex drive follows the style's own delay field exactly; the other style's
    field changes nothing."""
    base, trip = _drive_s(style, FIELD[style], 1e-6)
    moved, trip2 = _drive_s(style, FIELD[style], delay)
    assert trip2 == trip
    assert abs((moved - base) - (delay - 1e-6)) < EXACT_S
    other = FIELD["l298" if style == "mosfet" else "mosfet"]
    same, _ = _drive_s(style, other, delay)
    base_default, _ = _drive_s(style, other, 1e-6)
    assert same == base_default


@pytest.mark.parametrize("style", ["mosfet", "l298"])
def test_vector_and_engine_take_the_same_delay(style):
    """The vectorised path's forward time moves with the same field as the engine's."""
    board = with_value(BoardParams(), "hbridge.style", style)
    d = [reflex_batch(board, {FIELD[style]: x})["t_forward_s"] for x in (1e-6, 3e-6)]
    assert np.all(np.abs((d[1] - d[0]) - 2e-6) < EXACT_S)
