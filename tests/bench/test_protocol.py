"""The protocol's framing (host library) and the firmware's robustness against bad input."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reflexsim.device import (
    MICROS_WRAP,
    SEQ_WRAP,
    MicrosUnwrapper,
    ProtocolError,
    SeqTracker,
    checksum,
    frame,
    parse_event_body,
    unframe,
)
from reflexsim.mcu.simavr import Mcu

#: Simulated time allowed for the answer to one PING after a burst of junk (s): the junk
#: (≤ 300 bytes) and the ERR lines it causes take < 0.1 s at 93.5 µs per byte.
ANSWER_WITHIN_S = 0.3
BOOT_S = 0.05


def test_checksum_is_nmea_xor():
    # The NMEA 0183 reference sentence $GPGLL,4916.45,N,12311.12,W,225444,A,*1D
    assert checksum("GPGLL,4916.45,N,12311.12,W,225444,A,") == 0x1D
    assert frame("PING") == b"PING*%02X\r\n" % (ord("P") ^ ord("I") ^ ord("N") ^ ord("G"))


_text = st.text(st.characters(min_codepoint=32, max_codepoint=126, exclude_characters="*"),
                max_size=60)


@given(_text)
def test_frame_roundtrip(text):
    assert unframe(frame(text).decode("ascii")) == text


@given(_text, st.integers(0, 255))
def test_corruption_detected(text, flip):
    line = bytearray(frame(text + "X"))
    line[0] ^= flip or 1  # one corrupted byte before '*' changes the XOR
    if line[0] in b"*\r\n":
        return
    with pytest.raises(ProtocolError):
        unframe(line.decode("latin-1"))


@pytest.mark.parametrize("line", ["PING", "PING*", "PING*ZZ", "PING*1", "OK PING*00"],
                         ids=["none", "empty", "nonhex", "short", "wrong"])
def test_unframe_rejects(line):
    with pytest.raises(ProtocolError):
        unframe(line)


def test_event_body():
    assert parse_event_body("EV 123 detect temp_cx100=4001 adc=670") == \
        (123, "detect", {"temp_cx100": 4001, "adc": 670})
    with pytest.raises(ProtocolError):
        parse_event_body("EV x detect")


def test_micros_wrap_and_small_steps_back():
    u = MicrosUnwrapper()
    assert u(MICROS_WRAP - 10) == MICROS_WRAP - 10
    assert u(5) == MICROS_WRAP + 5          # wrapped forward
    assert u(MICROS_WRAP - 20) == MICROS_WRAP - 20  # an ISR stamp printed late: stays back
    assert u(100) == MICROS_WRAP + 100


def test_seq_drops_across_wrap():
    s = SeqTracker()
    for seq in (SEQ_WRAP - 2, SEQ_WRAP - 1, 1, 2, 5):
        s(seq)
    assert s.dropped == 1 + 2 and s.received == 5


@pytest.fixture(scope="module")
def booted(firmware):
    m = Mcu(firmware.elf)
    m.run_until(BOOT_S)
    m.take_uart_text()
    return m


def _answers(m: Mcu, payload: bytes) -> list[str]:
    """Send ``payload``, then a newline and PING; run until the PING's answer; all lines."""
    m.uart_send(payload + b"\n" + frame("PING"))
    t_end = m.t_s + ANSWER_WITHIN_S
    text = ""
    while "OK PING*" not in text or not text.endswith("\n"):
        assert m.t_s < t_end, f"no answer to PING; got {text!r}"
        m.run_until(t_end, stop_on_uart=True)
        text += m.take_uart_text()
    return [ln for ln in text.split("\r\n") if ln]


_junk = st.one_of(
    st.binary(max_size=200),                                         # noise
    st.binary(min_size=64, max_size=300).map(lambda b: b.replace(b"\n", b"x")),  # overlong
    _text.map(lambda t: t.encode() + b"*%02X" % (checksum(t) ^ 0x5A)),  # bad checksum
    _text.map(lambda t: frame("X" + t.upper())[:-2]),                # unknown command
)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=_junk)
def test_firmware_survives_junk_then_answers_ping(booted, junk):
    lines = _answers(booted, junk)
    for ln in lines:
        unframe(ln)  # every line the firmware writes is checksummed
    assert lines[-1].startswith("OK PING*")
    # A stack or buffer overrun would have reset the MCU: the banner must not reappear.
    assert not any(ln.startswith("# reflex_gripper") for ln in lines)


def test_junk_gets_err_codes(booted):
    assert _answers(booted, b"x" * 100)[-2].startswith("ERR 2 ")
    assert _answers(booted, b"PING*00")[-2].startswith("ERR 1 ")
    assert _answers(booted, frame("FROB")[:-2])[-2].startswith("ERR 3 ")
    assert _answers(booted, frame("SET pwm 999")[:-2])[-2].startswith("ERR 5 ")
