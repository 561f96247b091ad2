"""With no object in the fingers the emulated Nano's bead is in air: it cools with the air's
time constant, and no contact is reported. (Before, a session without an object was a
contact with an object at ambient temperature: a spurious ``contact.start`` at every
removal, and a bead that cooled with the contact's 1 s instead of the air's 15 s.)"""

from __future__ import annotations

import math

import pytest

from reflexsim.blocks.thermal import bead_tau_s
from reflexsim.mcu import serve
from reflexsim.params import BoardParams

#: Object below the comparator's trip (39.6 degC on defaults): the bead heats without a
#: reflex, so its temperature is carried into the session after the removal.
WARM_C, AMBIENT_C = 35.0, 25.0
HELD_S, AFTER_S = 1.0, 0.5
#: The bead is one exact exponential per session (the engine's closed form): rounding only.
TEMP_RTOL = 1e-9


def test_a_removed_object_leaves_the_bead_cooling_in_air(firmware):
    board = BoardParams()
    n = serve.EmulatedNano(board, firmware.elf, serve.Scenario(WARM_C, AMBIENT_C, 0.0))
    assert not [e for e in n.all_events() if e.kind == "contact.start"]  # idle: no object
    n.place()
    n.advance(HELD_S)
    t_r, temp_r = n.t_s, n.bead_temp_c()
    assert AMBIENT_C + 1.0 < temp_r < WARM_C  # it warmed, below the trip
    n.remove()
    n.advance(t_r + AFTER_S)
    dt = n.t_s - t_r
    tau_air = bead_tau_s(False, board.thermal)
    want = AMBIENT_C + (temp_r - AMBIENT_C) * math.exp(-dt / tau_air)
    assert n.bead_temp_c() == pytest.approx(want, rel=TEMP_RTOL)
    kinds = [e.kind for e in n.all_events()]
    assert kinds.count("contact.start") == 1  # the placement's only


def test_a_session_change_with_the_bead_tripped_is_told_once(firmware):
    """A placement or removal while the bead is above the comparator's trip restarts it at
    ambient (a new board cannot start tripped): the emulator says so, once."""
    n = serve.EmulatedNano(BoardParams(), firmware.elf, serve.Scenario(60.0, AMBIENT_C, 0.0))
    n.place()
    n.advance(HELD_S)  # the reflex trips at 39.6 degC and releases: the bead cools in air
    assert n.bead_temp_c() >= n.sim.board.t_trip_c - serve.TRIP_GUARD_K
    assert serve.HOT_RESTART_WARNING not in n.new_warnings()
    n.remove()
    assert n.bead_temp_c() == AMBIENT_C
    assert n.new_warnings().count(serve.HOT_RESTART_WARNING) == 1
    n.place()
    n.advance(n.t_s + HELD_S)
    n.remove()
    assert n.restarted_hot == 2 and serve.HOT_RESTART_WARNING not in n.new_warnings()
