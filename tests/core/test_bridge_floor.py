"""The L298 drop's low-current floor (blocks/hbridge.py): ``max(v_floor_v, v_sat_v + r_sat_ohm
· i)`` as two affine pieces of a driven state, the engine following them across the knee, and
the MOSFET bridge (the default board) not touched by it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import hbridge as hb
from reflexsim.cli import main
from reflexsim.params import BoardParams, ParameterError, with_value
from reflexsim.race import run_race
from reflexsim.simulation import simulate

#: The pieces are sums of two or three float64 terms of order 30 V: their voltages agree at
#: the knee to a few ulp of the supply.
PIECE_ABS_V = 1e-12


@settings(max_examples=40, deadline=None)
@given(state=st.sampled_from(["forward", "reverse"]), vs=st.floats(4.5, 46.0),
       v_sat=st.floats(0.0, 5.0), r_sat=st.floats(0.0, 100.0), v_floor=st.floats(0.0, 5.0),
       i=st.floats(-5.0, 5.0))
def test_driven_pieces_are_the_drop_law(state, vs, v_sat, r_sat, v_floor, i):
    """Every driven L298 state's pieces cover the current, are continuous and give the drop
    law at any current: the bridge presents ``±(V_s - max(v_floor, v_sat + r_sat i_d))``,
    ``i_d`` the current in the driven direction."""
    p = hb.HBridgeParams(style="l298", v_sat_v=v_sat, r_sat_ohm=r_sat, v_floor_v=v_floor)
    pieces = hb.drive_segments(state, vs, p)
    assert pieces[0].i_lo == -math.inf and pieces[-1].i_hi == math.inf
    for a, b in zip(pieces, pieces[1:], strict=False):
        assert a.i_hi == b.i_lo
        assert a.v_src - a.r_series * a.i_hi == pytest.approx(b.v_src - b.r_series * b.i_lo,
                                                              abs=PIECE_ABS_V)
    sign = 1.0 if state == "forward" else -1.0
    lo, hi, v, r = pieces[hb.segment_at(pieces, i)]
    law = sign * (vs - float(hb.l298_drop_v(sign * i, p)))
    assert v - r * i == pytest.approx(law, abs=PIECE_ABS_V * max(1.0, r_sat))


def test_the_floor_at_the_defaults():
    """2.0 V (three junctions and two saturations); the knee at 0.8 A; below it the L298 is a
    constant 2.0 V drop, above it the affine law; the MOSFET bridge has one piece."""
    p = hb.HBridgeParams(style="l298")
    assert p.v_floor_v == hb.L298_V_FLOOR_V == 2.0
    assert hb.l298_knee_current_a(p) == pytest.approx(0.8, rel=1e-15)
    (lo, hi) = hb.drive_segments("forward", 30.0, p)
    assert lo == (-math.inf, hb.l298_knee_current_a(p), 28.0, 0.0)
    assert hi[1:] == (math.inf,) + hb.drive_source("forward", 30.0, p)
    assert hb.segment_at((lo, hi), 0.0) == 0 and hb.segment_at((lo, hi), 1.0) == 1
    assert float(hb.l298_drop_v(0.3, p)) == 2.0 and float(hb.l298_drop_v(1.5, p)) == 2.7
    # the knee's limits: no series resistance, the floor above or below the constant part
    assert hb.l298_knee_current_a(replace(p, r_sat_ohm=0.0)) == math.inf
    assert hb.drive_segments("forward", 30.0, replace(p, r_sat_ohm=0.0)) == (
        (-math.inf, math.inf, 28.0, 0.0),)
    assert hb.l298_knee_current_a(replace(p, r_sat_ohm=0.0, v_floor_v=1.0)) == -math.inf
    assert len(hb.drive_segments("forward", 30.0, hb.HBridgeParams())) == 1


@pytest.mark.parametrize("vs, r_load", [(12.0, 35.0), (30.0, 16.0), (46.0, 5.0)])
def test_load_current_solves_the_pieces(vs, r_load):
    """The settled current into a resistor is the drop law's fixed point."""
    p = hb.HBridgeParams(style="l298")
    i = hb.load_current_a(hb.drive_segments("forward", vs, p), r_load)
    assert i * r_load == pytest.approx(vs - float(hb.l298_drop_v(i, p)), rel=1e-14)


def test_the_floor_is_a_validated_field(capsys):
    with pytest.raises(ParameterError, match="v_floor_v"):
        with_value(BoardParams(), "hbridge.v_floor_v", 6.0)
    assert main(["race", "--set", "hbridge.v_floor_v=-1"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "v_floor_v" in lines[0] and "[0, 5] V" in lines[0]


def test_the_mosfet_race_ignores_the_floor():
    """The default board (MOSFET style) does not see the L298's floor: its race is the same
    whatever v_floor_v."""
    base = run_race(BoardParams(), record=False).to_dict()
    other = run_race(with_value(BoardParams(), "hbridge.v_floor_v", 4.0), record=False).to_dict()
    base.pop("params"), other.pop("params")
    assert base == other


def test_the_engine_crosses_the_knee_both_ways():
    """The L298 at 30 V into the default 16 ohm: the current rises from zero through the
    knee (0.8 A), peaks, and falls back below it as the motor speeds up; the recorded
    bridge voltage follows the floor below the knee and the affine law above."""
    b = with_value(BoardParams(), "hbridge.style", "l298")
    res = simulate(b, brain=False)
    tr = res.trace
    fwd = res.events.first("reflex.fired").t_s
    stop = res.events.first("motor.stall").t_s
    m = (tr.t_s > fwd) & (tr.t_s < stop)
    i, v = tr["i_motor"][m], tr["v_motor"][m]
    knee = hb.l298_knee_current_a(b.hbridge)
    above = i > knee
    assert above.any() and (~above).any()
    assert np.count_nonzero(np.diff(above.astype(int))) >= 2  # up, then down
    law = b.supply.motor_v - hb.l298_drop_v(i, b.hbridge)
    #: The trace samples the closed forms: the terminal voltage is the law to rounding.
    np.testing.assert_allclose(v, law, rtol=0, atol=1e-9)
