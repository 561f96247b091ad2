"""A misbehaving device on a real pseudo-terminal, for the bench scripts' handling of what a
real serial line can do and the emulated Nano never does: noise, partial lines, a line of a
megabyte, silence, a pulled cable.

It speaks just enough of ``firmware/reflex_gripper/PROTOCOL.md`` for
``bench/measure_release.py`` and ``bench/threshold_sweep.py`` (``PING``, ``STATUS``, ``GET``,
``SET``, ``STREAM``, ``GRIP`` and a trial's events with a telemetry line before each, every
line with its ``*HH`` checksum) and misbehaves as told from a given ``GRIP`` on. The logic under
test is the host's (reflexsim.device and bench/), over a real pty opened by pyserial; the
firmware's own protocol is tested against the real sketch in simavr elsewhere.
"""

from __future__ import annotations

import os
import random
import threading

from reflexsim.protocol import frame, unframe

__all__ = ["FakeNano", "MISBEHAVIOURS", "TRIAL_EVENTS"]

#: One trial's events after GRIP: (µs after the grip, firmware kind, fields).
TRIAL_EVENTS = ((0, "grip", ""), (10_000, "reflex", ""), (30_000, "detect", " temp_cx100=4000"),
                (31_000, "open", ""), (40_000, "release", ""), (100_000, "rearm", ""))

#: What the device does from its ``bad_from``-th GRIP on.
MISBEHAVIOURS = ("noise", "megaline", "bad_fields", "partial_then_silent", "silent",
                 "disconnect", "inject")


class FakeNano:
    """A scripted device on the master side of a pty; :attr:`url` is the slave's path.

    Parameters
    ----------
    how : str
        One of :data:`MISBEHAVIOURS`, or ``"good"``.
    inject : bytes
        What ``"inject"`` sends (then CR LF) before each bad trial's detect.
    bad_from : int
        The GRIP (1-based) from which it misbehaves.
    seed : int
        Seed of the noise bytes.
    """

    def __init__(self, how: str = "good", bad_from: int = 3, seed: int = 0,
                 inject: bytes = b"") -> None:
        self.how, self.bad_from, self.inject = how, bad_from, inject
        self._rng = random.Random(seed)
        self._master, self._slave = os.openpty()
        self.url = os.ttyname(self._slave)
        self.grips = 0
        self._seq = 0
        self._t_us = 1_000_000
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="fakenano", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ wire
    def _send(self, data: bytes) -> None:
        view = memoryview(data)
        while view and not self._closed:
            try:
                n = os.write(self._master, view)
            except OSError:
                return
            view = view[n:]

    def _line(self, body: str) -> None:
        self._send(frame(body))

    def _run(self) -> None:
        buf = b""
        while not self._closed:
            try:
                chunk = os.read(self._master, 4096)
            except OSError:
                return
            if not chunk:
                return
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for raw in lines:
                try:
                    body = unframe(raw.decode("latin-1").rstrip("\r"))
                except Exception:  # noqa: BLE001 - the host sent something odd: ignore it
                    continue
                self._answer(body)

    def _answer(self, body: str) -> None:
        cmd = body.split()[0].upper() if body.split() else ""
        bad = self.how != "good" and self.grips >= self.bad_from
        if bad and self.how in ("silent", "partial_then_silent"):
            return
        self._t_us += 1000
        if cmd == "PING":
            self._line("OK PING")
        elif cmd == "STATUS":
            self._line(f"OK STATUS t={self._t_us} temp_cx100=2500 adc=500 q=0 drive=0 hot=0 "
                       "reflex=0 reset=0 auto=1 stream=0 rx_drop=0")
        elif cmd == "GRIP":
            self._line("OK GRIP")
            self.grips += 1
            self._trial()
        elif cmd == "GET" and len(body.split()) == 2:
            self._line(f"OK GET {body.split()[1]} 4000")
        elif cmd in ("SET", "STREAM"):
            self._line(f"OK {cmd} {' '.join(body.split()[1:])}")
        else:
            self._line(f"OK {cmd}")

    def _trial(self) -> None:
        t0 = self._t_us
        self._t_us += 200_000
        bad = self.how != "good" and self.grips >= self.bad_from
        for i, (dt, kind, fields) in enumerate(TRIAL_EVENTS):
            self._seq += 1  # a telemetry line before each event (STREAM's, 1 kHz)
            self._line(f"T {self._seq} {t0 + dt - 500} 680 {int(i >= 1)} 3990 0")
            if bad and i == 2:
                self._misbehave()
                if self.how in ("silent", "partial_then_silent", "disconnect"):
                    return
            self._line(f"EV {t0 + dt} {kind}{fields}")

    def _misbehave(self) -> None:
        if self.how == "noise":  # binary noise, bad checksums (event, telemetry), a bare CR
            self._send(bytes(self._rng.randrange(256) for _ in range(300)) + b"\r\n")
            self._send(b"EV 5 det\x00\xff*ZZ\r\nT 9 x*00\r\n\r")
        elif self.how == "megaline":  # a megabyte without a newline, then one
            self._send(b"A" * (1 << 20) + b"\r\n")
        elif self.how == "bad_fields":  # good checksum, nonsense fields
            self._line("EV 12 detect temp_cx100=abc")
            self._line("EV notanumber open")
        elif self.how == "partial_then_silent":  # half a line, then nothing more
            self._send(b"EV 123 ope")
        elif self.how == "disconnect":  # the cable pulled: the pty's master side closes
            self.close()
        elif self.how == "inject":  # given bytes, then a line end
            self._send(self.inject + b"\r\n")

    def close(self) -> None:
        """Close the device's end (the host then reads EIO: the port went away)."""
        if self._closed:
            return
        self._closed = True
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
