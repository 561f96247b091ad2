"""`reflexsim serve` through real pyserial, over a real pty and over TCP."""

from __future__ import annotations

import signal

import pytest
import serial

from reflexsim.device import CommandError, Device, frame, unframe

from .conftest import start_serve

#: pyserial read timeout (s) for one reply line; the emulator answers within a few ms of
#: simulated time but runs at ~1x real time, plus process scheduling on a busy machine.
READ_TIMEOUT_S = 5.0


def _raw_exchange(port: serial.SerialBase, text: str | bytes) -> str:
    port.write(frame(text) if isinstance(text, str) else text)
    while True:
        line = port.readline().decode("latin-1")
        assert line.endswith("\r\n"), f"timed out waiting for a reply to {text}: {line!r}"
        body = unframe(line)  # raises on a bad checksum
        if body.startswith(("OK", "ERR")):
            return body


@pytest.mark.parametrize("which", ["served_pty", "served_tcp"], ids=["pty", "tcp"])
def test_plain_pyserial_gets_checksummed_answers(which, request):
    served = request.getfixturevalue(which)
    url = served.url
    assert url.startswith("/dev/pts/") if which == "served_pty" else url.startswith("socket://")
    with serial.serial_for_url(url, baudrate=115200, timeout=READ_TIMEOUT_S) as port:
        port.reset_input_buffer()
        assert _raw_exchange(port, "PING") == "OK PING"
        assert _raw_exchange(port, "VERSION").startswith("OK VERSION 1.0.0 proto=1")
        assert _raw_exchange(port, "NOPE").startswith("ERR 3 ")
        assert _raw_exchange(port, b"PING*00\r\n").startswith("ERR 1 ")
        assert _raw_exchange(port, "PING") == "OK PING"


def test_device_commands_and_events(served_tcp):
    with Device.open(served_tcp.url) as dev:
        st = dev.status()
        assert st["drive"] == 1 and st["reflex"] == 0
        dev.set("close_ms", 20)
        assert dev.get("close_ms") == 20
        with pytest.raises(CommandError) as err:
            dev.set("pwm", 300)
        assert err.value.code == 5
        dev.command("STREAM 100")
        t1 = dev.telemetry(READ_TIMEOUT_S)
        t2 = dev.telemetry(READ_TIMEOUT_S)
        dev.command("STREAM 0")
        assert t1 is not None and t2 is not None and t2.t_s > t1.t_s
        assert 0 <= t1.adc <= 1023 and t1.q in (0, 1)
        assert dev.stats.bad_lines == 0


def test_control_lines_change_scenario(served_pty):
    assert served_pty.control("status").startswith("status t_s=")
    assert served_pty.control("object 70").startswith("ok object 70")
    assert "object_c=70" in served_pty.control("status")
    assert served_pty.control("object 60").startswith("ok")
    assert served_pty.control("ambient hot").startswith("error:")
    assert served_pty.control("frobnicate").startswith("error:")


def test_vanished_server_gives_clear_error(firmware):
    s = start_serve("--tcp", "0")
    dev = Device.open(s.url)
    assert s.stop(signal.SIGINT) == 0  # clean exit on SIGINT too
    with pytest.raises(Exception, match="went away|no reply"):
        for _ in range(3):
            dev.command("PING", timeout_s=READ_TIMEOUT_S)
    dev.close()


def test_sigterm_exits_cleanly(firmware):
    s = start_serve("--pty")
    assert s.stop(signal.SIGTERM) == 0
