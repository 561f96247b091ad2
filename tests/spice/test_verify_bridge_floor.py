"""Solver verification of the L298's low-current floor: the behavioural bridge netlist
(``netlists/lib/hbridge.sub``, the drop law ``max(vfl, vsat + rsat i)`` in B-sources) against
the engine's pieces, in ngspice, on the floor (12 V into 35 ohm: every current below the knee)
and across the knee (30 V into 16 ohm: the override rises through it, the PWM stays below)."""

from __future__ import annotations

import pytest

from reflexsim.blocks import hbridge as hb
from reflexsim.params import BoardParams, with_value
from reflexsim.spice.verification import _hbridge


@pytest.mark.parametrize("values", [{"supply.motor_v": 12.0, "motor.r_ohm": 35.0},
                                    {"supply.motor_v": 30.0, "motor.r_ohm": 16.0}])
def test_the_netlist_bridge_carries_the_floor(values):
    board = BoardParams()
    for name, x in values.items():
        board = with_value(board, name, x)
    checks, _ = _hbridge(board)
    bad = [f"{c.metric}: {c.behavioural:.6g} vs {c.spice:.6g} ({c.error:.3g}, tolerance "
           f"{c.tolerance:g})" for c in checks if not c.passed]
    assert bad == []
    rows = {c.metric: c for c in checks}
    level = rows["override output voltage (l298)"]
    hp = with_value(board, "hbridge.style", "l298").hbridge
    i = hb.load_current_a(hb.drive_segments("forward", board.supply.motor_v, hp),
                          board.motor.r_ohm)
    below = i < hb.l298_knee_current_a(hp)
    assert below == (values["supply.motor_v"] == 12.0)
    if below:  # on the floor the winding sees the supply less the floor exactly
        assert level.behavioural == pytest.approx(12.0 - hp.v_floor_v, rel=1e-14)
