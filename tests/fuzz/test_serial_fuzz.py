"""Hypothesis over the serial protocol, both ends.

Host: :class:`~reflexsim.device.Device` over pyserial's real ``loop://`` port (what it writes
comes back as what it reads) and over a real TCP socket to a scripted peer: any line, valid
checksum or not, is counted and raised as :class:`~reflexsim.device.MalformedLineError` by
the call that consumes it; the reader thread survives and the next line is handled.

Firmware: random command lines (valid checksums) built from PROTOCOL.md's command and key
tables; every line gets exactly one checksummed reply, and ``OK`` only when the tables say
the line is valid.
"""

from __future__ import annotations

import socket
import threading

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reflexsim.device import Device, DeviceError, MalformedLineError, checksum, frame
from reflexsim.mcu.build import build_firmware

from .tally import record

#: Wait (s) for the reader thread to hand over a line that is already in the loop buffer.
LINE_WAIT_S = 5.0

_heads = st.sampled_from(["OK", "ERR", "EV", "T", "OK STATUS", "OK GET", "EV 5 detect",
                          "T 1 2", "#", "C", ""])
_words = st.text(st.characters(min_codepoint=0, max_codepoint=0x2FF,
                               exclude_characters="\r\n"), max_size=30)


@st.composite
def device_lines(draw):
    """A line as a device might garble it: a real head, random words, and a correct, wrong
    or missing checksum."""
    text = (draw(_heads) + " " + draw(_words)).strip()
    text = text.replace("*", "")
    how = draw(st.sampled_from(["good", "bad", "none"]))
    if how == "good":
        sum_ = checksum(text.encode("latin-1", errors="replace"))
    elif how == "bad":
        sum_ = checksum(text.encode("latin-1", errors="replace")) ^ draw(st.integers(1, 255))
    return text.encode("latin-1", errors="replace") + \
        (b"" if how == "none" else b"*%02X" % sum_) + b"\r\n"


@pytest.fixture(scope="module")
def looped():
    dev = Device(_loop(), "loop://")
    yield dev
    dev.close()


def _loop():
    import serial

    return serial.serial_for_url("loop://", timeout=0.05)


@settings(max_examples=300, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line=device_lines())
def test_device_survives_any_line(looped, line):
    dev = looped
    bad_before = dev.stats.bad_lines
    dev.send_raw(line + frame("EV 7 hold"))  # the sentinel: a good event after it
    raised = 0
    while True:
        try:
            ev = dev.next_event(LINE_WAIT_S)
        except MalformedLineError:
            raised += 1
            continue
        assert ev is not None, f"reader stalled after {line!r}"
        if ev.data.get("event") == "hold" and ev.data.get("micros") == 7:
            break
    bad = dev.stats.bad_lines - bad_before
    assert dev._reader.is_alive() and dev.error is None
    assert raised <= bad <= 1
    # A bad reply or telemetry line is raised by command()/telemetry(), not by next_event.
    if bad and not raised:
        dev.clear_telemetry()
    record("clear_error" if bad else "accepted_valid", repr(line[:40]))


class ScriptedPeer:
    """A TCP peer that answers every line it gets with the next scripted bytes."""

    def __init__(self, script: list[bytes]) -> None:
        self.script = list(script)
        self._srv = socket.create_server(("127.0.0.1", 0))
        self.url = f"socket://127.0.0.1:{self._srv.getsockname()[1]}"
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self) -> None:
        conn, _ = self._srv.accept()
        with conn:
            buf = b""
            while self.script:
                data = conn.recv(4096)
                if not data:
                    return
                buf += data
                while b"\n" in buf and self.script:
                    _, buf = buf.split(b"\n", 1)
                    conn.sendall(self.script.pop(0))
            conn.recv(1)  # hold the connection until the client closes

    def close(self) -> None:
        self._srv.close()


def _raw(text: str) -> bytes:
    return text.encode() + b"*%02X\r\n" % checksum(text)


@pytest.mark.parametrize("reply,call", [
    ("OK STATUS t=abc", "status"), ("OK STATUS t=-5", "status"), ("OK STATUS t", "status"),
    ("OK GET", "get"), ("OK GET pwm abc", "get"), ("OK GET other 5", "get"),
    ("OK GET pwm 5 6", "get"), ("ERR x y", "get"), ("OK", "get"),
], ids=lambda v: v.replace(" ", "_") if isinstance(v, str) else v)
def test_malformed_replies_are_device_errors(reply, call):
    peer = ScriptedPeer([_raw("OK PING"), _raw(reply), _raw("OK PING")])
    try:
        dev = Device.open(peer.url, boot_timeout_s=LINE_WAIT_S)
        with dev:
            with pytest.raises(DeviceError):
                dev.status(timeout_s=LINE_WAIT_S) if call == "status" else \
                    dev.get("pwm", timeout_s=LINE_WAIT_S)
            assert dev.command("PING", timeout_s=LINE_WAIT_S).command == "PING"
            assert dev.stats.bad_lines >= 1 and dev._reader.is_alive()
        record("clear_error", reply)
    finally:
        peer.close()


def test_malformed_event_with_good_checksum_then_commands_work():
    peer = ScriptedPeer([_raw("OK PING"), _raw("EV 5 detect temp_cx100=abc") + _raw("OK PING")])
    try:
        with Device.open(peer.url, boot_timeout_s=LINE_WAIT_S) as dev:
            assert dev.command("PING", timeout_s=LINE_WAIT_S).command == "PING"
            with pytest.raises(MalformedLineError, match="temp_cx100"):
                dev.next_event(LINE_WAIT_S)
            assert dev.error is None and dev._reader.is_alive()
        record("clear_error", "EV 5 detect temp_cx100=abc")
    finally:
        peer.close()


# ------------------------------------------------------------------ the firmware's side
#: (command, its argument count) from PROTOCOL.md, and the writable keys' ranges.
from tests.bench.test_protocol_tables import COMMANDS, READ_ONLY, WRITABLE  # noqa: E402

ARGS = dict(COMMANDS)
RANGES = {k: (lo, hi) for k, lo, hi in WRITABLE}
STREAM_RANGE = (0, 1000)


def _expect_ok(words: list[str]) -> bool:
    """Whether PROTOCOL.md's tables make this command line valid (state aside: GRIP may get
    ERR 6 while hot, which the generator avoids by keeping the object away)."""
    if not words or words[0].upper() not in ARGS:
        return False
    cmd, args = words[0].upper(), words[1:]
    if len(args) != ARGS[cmd]:
        return False

    def integer(v: str) -> int | None:
        d = v[1:] if v[:1] in "+-" else v
        return int(v) if d.isdigit() and d.isascii() else None

    if cmd == "GET":
        return args[0].lower() in RANGES or args[0].lower() in READ_ONLY
    if cmd == "SET":
        v = integer(args[1])
        lo_hi = RANGES.get(args[0].lower())
        return lo_hi is not None and v is not None and lo_hi[0] <= v <= lo_hi[1]
    if cmd == "STREAM":
        v = integer(args[0])
        return v is not None and STREAM_RANGE[0] <= v <= STREAM_RANGE[1]
    return True


_cmd_word = st.sampled_from([*ARGS, *[c.lower() for c in ARGS], "PINGX", "SETT", "X"])
_arg = st.one_of(st.sampled_from([*RANGES, *READ_ONLY, "nokey"]),
                 st.integers(-70000, 70000).map(str), st.sampled_from(["+5", "-0", "1e3",
                                                                       "0x10", "9" * 25]))


@pytest.fixture(scope="module")
def console():
    from tests.bench.test_protocol_tables import Console

    c = Console(build_firmware().elf)
    assert c.reply("SET auto 0") == "OK SET auto 0"  # the brain never moves by itself
    return c


@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(words=st.lists(_arg, max_size=4), cmd=_cmd_word, sep=st.sampled_from([" ", "  "]))
def test_firmware_answers_every_line_as_its_tables_say(console, words, cmd, sep):
    text = sep.join([cmd, *words])
    if len(text) + 3 > 64:
        return
    lines = console.send(frame(text))
    replies = [ln for ln in lines if ln.startswith(("OK", "ERR"))]
    assert len(replies) == 1, lines
    assert not any(ln.startswith("# reflex_gripper") for ln in lines)  # no reset
    want = _expect_ok(text.split())
    got = replies[0].startswith("OK")
    if cmd.upper() == "GRIP" and replies[0].startswith("ERR 6"):
        got = want  # refused while the reflex is held: state, not syntax
    record("accepted_valid" if want else ("silent_accept" if got else "clear_error"), text)
    assert got == want, (text, replies[0])  # (send() checked every line's checksum)


class _ChunkedPort:
    """A port whose reads return the given chunks in order, then nothing until closed: the
    read boundaries a real link may cut a line at, made deterministic (a unit test of the
    reader's line assembly; the link itself is tested over real ptys and sockets)."""

    def __init__(self, chunks: list[bytes]) -> None:
        import threading

        self._chunks = list(chunks)
        self._closed = threading.Event()

    @property
    def in_waiting(self) -> int:
        return len(self._chunks[0]) if self._chunks else 0

    def read(self, n: int) -> bytes:
        if self._chunks:
            return self._chunks.pop(0)
        self._closed.wait(LINE_WAIT_S)
        return b""

    def write(self, data: bytes) -> int:
        return len(data)

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._closed.set()


@pytest.mark.parametrize("chunks", [
    [b"A" * 5000 + b"\r\n"],                     # one read
    [b"A" * 4097, b"\r\n"],                       # dropped just before its end arrives
    [b"A" * 3000, b"A" * 3000, b"A" * 3000 + b"\r\n"],
], ids=["one_read", "end_after_drop", "three_reads"])
def test_an_overlong_line_is_one_malformed_line_however_it_is_cut(chunks):
    """A line past MAX_LINE_BYTES is surfaced once, as one malformed line, when it ends,
    whatever the reads cut it into; the next line is read as usual."""
    from reflexsim.device import MAX_LINE_BYTES

    dev = Device(_ChunkedPort([*chunks, _raw("EV 7 detect")]), "chunks://")
    try:
        with pytest.raises(MalformedLineError, match=f"longer than {MAX_LINE_BYTES}"):
            dev.next_event(LINE_WAIT_S)
        e = dev.next_event(LINE_WAIT_S)
        assert e is not None and e.kind == "brain.detect"
        assert dev.stats.bad_lines == 1
    finally:
        dev.close()
