"""The emulated Nano in process: board sessions per placement, pins and bead carried over."""

from __future__ import annotations

import pytest

from reflexsim.device import frame
from reflexsim.mcu.serve import SLICE_S, EmulatedNano, Scenario
from reflexsim.params import BoardParams, with_value

CONTACT_DELAY_S = 0.05
#: The grip line is seen when its last byte leaves the UART (~30 bytes at 93.5 us) and
#: at the end of the slice in which that happens.
PLACE_LAG_MAX_S = 30 * 93.5e-6 + SLICE_S


def _run(n: EmulatedNano, t_end: float) -> None:
    while n.t_s < t_end:
        n.advance(min(n.t_s + SLICE_S, t_end))


@pytest.fixture()
def nano(firmware):
    b = with_value(BoardParams(), "thermal.tau_air_s", 0.3)
    n = EmulatedNano(b, firmware.elf, Scenario(60.0, 25.0, CONTACT_DELAY_S))
    _run(n, 0.05)
    return n


def test_grip_places_object_and_reflex_fires(nano):
    nano.feed(frame("GRIP"))
    _run(nano, 1.0)
    ev = nano.all_events()
    grip = next(e for e in ev if e.data.get("event") == "grip")
    contact = ev.first("contact.start", after_s=grip.t_s)
    assert contact.data["object_temp_c"] == 60.0
    assert 0 <= contact.t_s - (grip.t_s + CONTACT_DELAY_S) <= PLACE_LAG_MAX_S
    assert nano.sessions == 2
    # The new board took the MCU's pins: RESET high, so the 555 can fire.
    fired, sensed = ev.first("reflex.fired"), ev.first("brain.reflex_sensed")
    assert fired is not None and sensed is not None and sensed.t_s >= fired.t_s - 1e-3
    assert b"OK GRIP*" in nano.take_output()


def test_bead_temperature_carried_into_next_session(nano):
    nano.control("place 0")
    _run(nano, nano.t_s + 0.2)
    warm = nano.bead_temp_c()
    assert warm > 30.0
    assert nano.control("remove") == "ok remove"
    assert nano.bead_temp_c() == pytest.approx(warm)
    assert nano.control("object 80").startswith("ok")
    assert nano.scenario.object_temp_c == 80.0
    assert nano.control("contact_delay -1").startswith("error:")
