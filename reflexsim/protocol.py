"""Framing of the gripper's serial protocol (``firmware/reflex_gripper/PROTOCOL.md``),
shared by the host library (:mod:`reflexsim.device`), the co-simulation and the emulated
device: NMEA-style ``*HH`` checksums, event and reply parsing, ``micros()`` unwrapping and
telemetry sequence tracking. Pure functions of text; no I/O.
"""

from __future__ import annotations

from typing import Any

from .errors import ProtocolError

__all__ = [
    "MICROS_WRAP",
    "SEQ_WRAP",
    "DEVICE_KINDS",
    "ProtocolError",
    "checksum",
    "frame",
    "unframe",
    "is_int",
    "field_value",
    "check_reply",
    "parse_event_body",
    "event_kind",
    "MicrosUnwrapper",
    "SeqTracker",
]

#: ``micros()`` is an unsigned 32-bit count of µs.
MICROS_WRAP = 1 << 32
#: Telemetry sequence numbers are unsigned 16-bit.
SEQ_WRAP = 1 << 16

#: Firmware event kinds (``EV <micros> <kind>``) → :data:`reflexsim.events.KINDS`; the rest
#: become ``brain.log`` with ``data["event"]`` = the firmware's kind.
DEVICE_KINDS = {
    "detect": "brain.detect",
    "clear": "brain.clear",
    "open": "brain.release_cmd",
    "stop": "brain.stop_cmd",
    "reflex": "brain.reflex_sensed",
    "reset": "monostable.reset",
    "rearm": "monostable.reset_release",
    # The gripper's release sensor: on the bench, the release itself.
    "release": "release.clear",
}


def checksum(text: str | bytes) -> int:
    """XOR of all bytes of ``text`` (NMEA 0183 convention), 0..255."""
    data = text.encode("latin-1") if isinstance(text, str) else text
    s = 0
    for b in data:
        s ^= b
    return s


def frame(text: str) -> bytes:
    """``text`` as one protocol line: ``text*HH`` CR LF (ASCII)."""
    if "*" in text or "\n" in text or "\r" in text:
        raise ValueError(f"a protocol line cannot contain '*', CR or LF: {text!r}")
    return f"{text}*{checksum(text):02X}\r\n".encode("ascii")


def unframe(line: str) -> str:
    """The text before ``*HH`` of a received line (CR LF already stripped or not).

    Raises
    ------
    ProtocolError
        If the checksum is missing or wrong.
    """
    line = line.rstrip("\r\n")
    star = line.rfind("*")
    if star < 0 or len(line) - star != 3:
        raise ProtocolError(f"no *HH checksum: {line[:80]!r}")
    body, hh = line[:star], line[star + 1:]
    try:
        want = int(hh, 16)
    except ValueError:
        raise ProtocolError(f"checksum {hh!r} is not hex: {line[:80]!r}") from None
    if checksum(body) != want:
        raise ProtocolError(f"checksum {hh} != {checksum(body):02X}: {line[:80]!r}")
    return body


def is_int(v: str) -> bool:
    """A decimal integer as the firmware prints it (ASCII digits, optional minus)."""
    d = v[1:] if v.startswith("-") else v
    return d.isascii() and d.isdigit() and len(d) <= 20


def field_value(v: str) -> Any:
    return int(v) if is_int(v) else v


def check_reply(body: str) -> None:
    """A reply is ``OK <COMMAND> ...`` or ``ERR <code> <text>``."""
    p = body.split()
    if len(p) < 2:
        raise ProtocolError("reply without a command")
    if p[0] == "ERR" and not (p[1].isascii() and p[1].isdigit() and len(p[1]) <= 3):
        raise ProtocolError("ERR without a numeric code")


def parse_event_body(body: str) -> tuple[int, str, dict[str, Any]]:
    """``(micros, kind, data)`` of an unframed ``EV <micros> <kind> [k=v ...]`` line."""
    parts = body.split()
    if len(parts) < 3 or parts[0] != "EV" or not is_int(parts[1]) or parts[1][0] == "-" \
            or int(parts[1]) >= MICROS_WRAP:
        raise ProtocolError(f"not an event line: {body[:80]!r}")
    data: dict[str, Any] = {}
    for kv in parts[3:]:
        k, sep, v = kv.partition("=")
        if not sep:
            raise ProtocolError(f"event field {kv!r} is not key=value: {body[:80]!r}")
        data[k] = field_value(v)
    return int(parts[1]), parts[2], data


def event_kind(fw_kind: str, data: dict[str, Any]) -> str:
    """Event kind for a firmware kind (unknown ones: ``brain.log``, noted in ``data``)."""
    kind = DEVICE_KINDS.get(fw_kind)
    if kind is None:
        data["event"] = fw_kind
        return "brain.log"
    return kind


class MicrosUnwrapper:
    """Extends a wrapping 32-bit µs counter: each value is placed nearest the previous one,
    so small steps back (an ISR time stamp printed after a later line) stay in place."""

    __slots__ = ("_last",)

    def __init__(self) -> None:
        self._last: int | None = None

    def __call__(self, raw: int) -> int:
        raw %= MICROS_WRAP
        if self._last is None:
            self._last = raw
            return raw
        d = (raw - self._last) % MICROS_WRAP
        if d >= MICROS_WRAP // 2:
            d -= MICROS_WRAP
        value = self._last + d
        self._last = max(self._last, value)
        return value


class SeqTracker:
    """Counts lost telemetry lines from gaps in 16-bit sequence numbers."""

    __slots__ = ("_last", "received", "dropped")

    def __init__(self) -> None:
        self._last: int | None = None
        self.received = 0
        self.dropped = 0

    def __call__(self, seq: int) -> int:
        """Record ``seq``; returns how many lines were lost just before it."""
        lost = 0
        if self._last is not None:
            lost = (seq - self._last - 1) % SEQ_WRAP
        self._last = seq
        self.received += 1
        self.dropped += lost
        return lost
