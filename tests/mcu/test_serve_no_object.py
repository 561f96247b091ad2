"""With no object in the fingers the emulated Nano's bead is in air: it cools with the air's
time constant, and no contact is reported. (Before, a session without an object was a
contact with an object at ambient temperature: a spurious ``contact.start`` at every
removal, and a bead that cooled with the contact's 1 s instead of the air's 15 s.)"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reflexsim.blocks.thermal import bead_tau_s
from reflexsim.mcu import serve
from reflexsim.params import BoardParams, with_value

#: Ambient of the tripped-bead case (the other test draws its own).
AMBIENT_C = 25.0
HELD_S, AFTER_S = 1.0, 0.5
#: The bead is one exact exponential per session (the engine's closed form): rounding only.
TEMP_RTOL = 1e-9


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tau_air_s=st.floats(0.3, 60.0), ambient_c=st.floats(15.0, 30.0),
       rise_k=st.floats(3.0, 8.0))
def test_a_removed_object_leaves_the_bead_cooling_in_air(firmware, tau_air_s, ambient_c,
                                                         rise_k):
    """Over the air's time constant, the ambient and the object (below the trip): the bead
    follows the air's exponential from the removal on."""
    board = with_value(BoardParams(), "thermal.tau_air_s", tau_air_s)
    warm_c = ambient_c + rise_k  # at most 38 degC: below the 39.6 degC trip
    n = serve.EmulatedNano(board, firmware.elf, serve.Scenario(warm_c, ambient_c, 0.0))
    assert not [e for e in n.all_events() if e.kind == "contact.start"]  # idle: no object
    n.place()
    n.advance(HELD_S)
    t_r, temp_r = n.t_s, n.bead_temp_c()
    assert ambient_c + 0.5 * rise_k < temp_r < warm_c  # it warmed, below the trip
    n.remove()
    n.advance(t_r + AFTER_S)
    dt = n.t_s - t_r
    want = ambient_c + (temp_r - ambient_c) * math.exp(-dt / bead_tau_s(False, board.thermal))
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
