"""Host side of the gripper's serial protocol (``firmware/reflex_gripper/PROTOCOL.md``).

:class:`Device` talks to a Nano running the sketch, or to its emulation
(``reflexsim serve``), over any pyserial URL (``/dev/ttyUSB0``, ``/dev/pts/7``,
``socket://localhost:5555``, ``loop://``). A reader thread checks every line's ``*HH``
checksum and sorts it: replies (``OK``/``ERR``) answer :meth:`Device.command`, events
(``EV``) become :class:`~reflexsim.events.Event` records on the device's time base
(``micros()`` unwrapped past its 2³² µs ≈ 71.6 min wrap), telemetry (``T``) becomes
:class:`Telemetry` with gaps in its sequence numbers counted as drops.

The framing helpers (:func:`checksum`, :func:`frame`, :func:`unframe`,
:func:`parse_event_body`) live in :mod:`reflexsim.protocol` (re-exported here), shared with
the co-simulation and the emulated device. A line that does not parse never stops the reader
thread: it is counted (``stats.bad_lines``) and raised as :class:`MalformedLineError` by the
call that would have consumed it.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from .errors import DeviceError
from .events import Event
from .protocol import (
    DEVICE_KINDS,
    MICROS_WRAP,
    SEQ_WRAP,
    MicrosUnwrapper,
    ProtocolError,
    SeqTracker,
    check_reply,
    checksum,
    event_kind,
    field_value,
    frame,
    is_int,
    parse_event_body,
    unframe,
)

__all__ = [
    "checksum",
    "frame",
    "unframe",
    "parse_event_body",
    "event_kind",
    "ProtocolError",
    "DeviceError",
    "MalformedLineError",
    "CommandError",
    "Reply",
    "Telemetry",
    "MicrosUnwrapper",
    "SeqTracker",
    "Device",
    "DEVICE_KINDS",
    "BAUDRATE",
    "MAX_LINE_BYTES",
    "MICROS_WRAP",
    "SEQ_WRAP",
]

BAUDRATE = 115200
#: Longest line (bytes) the reader collects: the sketch's own line buffer is far shorter, so a
#: line past it is noise; it is surfaced once, as one malformed line, when it ends.
MAX_LINE_BYTES = 4096


def _port_errors(*extra: type[BaseException]) -> tuple[type[BaseException], ...]:
    """What a vanished port raises (and ``extra``): pyserial's own errors, OSError, and on
    POSIX ``termios.error`` (``flush()`` drains the tty with ``tcdrain``; EIO once the other
    end is gone), which is not an OSError."""
    import serial

    try:
        import termios
    except ImportError:  # pragma: no cover - not POSIX
        return (serial.SerialException, OSError, *extra)
    return (serial.SerialException, OSError, termios.error, *extra)


class MalformedLineError(DeviceError):
    """A line from the device that does not parse (bad checksum or malformed fields), raised
    by the call that would have consumed it; the connection stays usable."""

    def __init__(self, line: str, why: str) -> None:
        self.line = line
        self.why = why
        super().__init__(f"malformed line from the device ({why}): {line[:80]!r}")


class _Bad:
    """Queue marker for a line that did not parse."""

    __slots__ = ("error",)

    def __init__(self, error: MalformedLineError) -> None:
        self.error = error


class CommandError(DeviceError):
    """The device answered ``ERR <code> <text>``."""

    def __init__(self, command: str, code: int, text: str) -> None:
        self.code = code
        self.text = text
        super().__init__(f"{command.split()[0] if command else '?'}: ERR {code} {text}")


@dataclass(frozen=True, slots=True)
class Reply:
    """An ``OK <COMMAND> [fields...]`` reply."""

    command: str
    fields: tuple[str, ...]

    def values(self) -> dict[str, Any]:
        """``key=value`` fields as a dict (ints where they parse)."""
        out: dict[str, Any] = {}
        for f in self.fields:
            k, sep, v = f.partition("=")
            if sep:
                out[k] = field_value(v)
        return out


@dataclass(frozen=True, slots=True)
class Telemetry:
    """One ``T`` line.

    Attributes
    ----------
    seq : int
        Sequence number (16 bit, wraps).
    t_s : float
        Device time (s), unwrapped.
    adc : int
        Last ADC code of the thermistor divider (0..1023).
    q : int
        Q-sense input level (0/1).
    temp_c : float
        The firmware's averaged temperature (°C).
    drive : int
        Drive mode (0 coast, 1 hold, 2 open, 3 close).
    t_host_s : float
        Host monotonic clock (s) when the line arrived.
    """

    seq: int
    t_s: float
    adc: int
    q: int
    temp_c: float
    drive: int
    t_host_s: float


_CLOSED = object()


@dataclass
class DeviceStats:
    """Counters of a :class:`Device` session."""

    lines: int = 0
    #: Lines that did not parse (bad checksum, malformed fields, noise without a newline).
    bad_lines: int = 0
    telemetry_dropped_device: int = 0
    telemetry_dropped_host: int = 0
    info: list[str] = field(default_factory=list)


class Device:
    """A gripper (real or emulated) on a serial port. Use :meth:`open`.

    Parameters
    ----------
    port : serial.SerialBase
        An open pyserial port (its read timeout is the reader thread's poll period).
    url : str
        For messages.
    telemetry_buffer : int
        Telemetry lines kept for :meth:`telemetry` (older ones are counted as host drops).
    """

    def __init__(self, port: Any, url: str, *, telemetry_buffer: int = 10000) -> None:
        self._port = port
        self.url = url
        self._replies: queue.Queue = queue.Queue()
        self._events: queue.Queue = queue.Queue()
        self._telemetry: deque = deque()
        self._telemetry_max = telemetry_buffer
        self._tcond = threading.Condition()
        self._cmd_lock = threading.Lock()
        self._clock = MicrosUnwrapper()
        self.seq = SeqTracker()
        self.stats = DeviceStats()
        self.error: DeviceError | None = None
        #: What :meth:`next_event` and :meth:`telemetry` do with a malformed line: None
        #: raises its :class:`MalformedLineError`; a callable gets the error and the call
        #: goes on waiting for the next good line (a long bench run records noise on the
        #: line as warnings instead of stopping at the first).
        self.on_malformed: Callable[[MalformedLineError], None] | None = None
        self._stop = threading.Event()
        self._reader = threading.Thread(target=self._read_loop, name="reflexsim-device",
                                        daemon=True)
        self._reader.start()

    # ------------------------------------------------------------------ open / close
    @classmethod
    def open(cls, url: str, *, baudrate: int = BAUDRATE, boot_timeout_s: float = 5.0,
             **kw: Any) -> Device:
        """Open ``url`` with pyserial and wait until the device answers ``PING``.

        A real Nano resets when its port opens (DTR) and needs ~1–2 s in its bootloader;
        ``boot_timeout_s`` bounds that wait.

        Raises
        ------
        DeviceError
            The port cannot be opened or nothing answers within ``boot_timeout_s``.
        """
        import serial

        # A serial port has one user: a second Device on the same tty would steal replies.
        # pyserial's exclusive flag takes an flock on tty paths (URLs ignore it).
        exclusive: dict[str, Any] = {} if "://" in url else {"exclusive": True}
        try:
            port = serial.serial_for_url(url, baudrate=baudrate, timeout=0.05, **exclusive)
        except (serial.SerialException, OSError, ValueError) as exc:
            if "lock" in str(exc).lower():
                raise DeviceError(f"serial port {url!r} is in use by another program or "
                                  "Device (only one may open it)") from None
            raise DeviceError(f"cannot open serial port {url!r}: {exc}") from None
        try:
            port.reset_input_buffer()
        except (serial.SerialException, OSError):  # pragma: no cover - port quirks
            pass
        dev = cls(port, url, **kw)
        deadline = time.monotonic() + boot_timeout_s
        while True:
            try:
                dev.command("PING", timeout_s=0.5)
                dev._forget_bad_events()  # boot noise from before the first answer
                return dev
            except CommandError:
                continue  # a half line from before we opened: ask again
            except DeviceError:
                if dev.error is not None or time.monotonic() >= deadline:
                    dev.close()
                    raise DeviceError(f"no answer to PING from {url!r} within "
                                      f"{boot_timeout_s:g} s") from None

    def close(self) -> None:
        """Stop the reader and close the port."""
        self._stop.set()
        if self._reader.is_alive() and threading.current_thread() is not self._reader:
            self._reader.join(timeout=1.0)
        try:
            self._port.close()
        except Exception:  # noqa: BLE001 - closing a vanished port may fail any way
            pass

    def __enter__(self) -> Device:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ reader
    def _fail(self, exc: BaseException) -> DeviceError:
        """Mark the port as gone (waiters wake up) and return the error that says so."""
        error = DeviceError(f"serial port {self.url!r} went away: {exc}")
        self.error = error
        self._replies.put(_CLOSED)
        self._events.put(_CLOSED)
        with self._tcond:
            self._tcond.notify_all()
        return error

    def _read_loop(self) -> None:

        buf = b""
        overlong = False  # inside a line already past MAX_LINE_BYTES (its start dropped)
        while not self._stop.is_set():
            try:
                chunk = self._port.read(max(1, self._port.in_waiting))
            except _port_errors(TypeError, AttributeError) as exc:
                if not self._stop.is_set():
                    self._fail(exc)
                return
            if not chunk:
                continue
            buf += chunk
            *lines, buf = buf.split(b"\n")
            # A line too long to be one (its start dropped already, or whole in this read)
            # is one malformed line, however the port's reads happened to cut it.
            first_overlong, overlong = overlong and bool(lines), overlong and not lines
            if len(buf) > MAX_LINE_BYTES:  # no newline for ages: noise on the line
                overlong, buf = True, b""
            now = time.monotonic()
            for k, raw in enumerate(lines):
                if (k == 0 and first_overlong) or len(raw) > MAX_LINE_BYTES:
                    self._bad(raw[-40:].decode("latin-1"),
                              f"a line longer than {MAX_LINE_BYTES} bytes", self._events)
                    continue
                try:
                    # A stray CR (a bare "\r" of noise) never belongs to a line.
                    self._dispatch(raw.decode("latin-1").strip("\r"), now)
                except Exception as exc:  # noqa: BLE001 - the reader must outlive any line
                    self._bad(raw.decode("latin-1"), f"unexpected {type(exc).__name__}",
                              self._events)

    def _bad(self, line: str, why: str, stream: Any) -> None:
        """Count a line that did not parse and hand it to the stream it belongs to."""
        self.stats.bad_lines += 1
        err = MalformedLineError(line, why)
        if stream is self._telemetry:
            with self._tcond:
                self._telemetry.append(_Bad(err))
                self._tcond.notify_all()
        else:
            stream.put(_Bad(err))

    def _stream_of(self, text: str) -> Any:
        """Where a bad line with this start is surfaced: replies (``OK``/``ERR``),
        telemetry (``T``), else events (``EV`` and unrecognisable noise, the unsolicited
        stream)."""
        head = text.split(" ", 1)[0]
        if head in ("OK", "ERR"):
            return self._replies
        if head == "T":
            return self._telemetry
        return self._events

    def _dispatch(self, line: str, now: float) -> None:
        if not line:
            return
        self.stats.lines += 1
        try:
            body = unframe(line)
        except ProtocolError as exc:
            self._bad(line, str(exc).split(":", 1)[0], self._stream_of(line))
            return
        head = body.split(" ", 1)[0]
        try:
            if head in ("OK", "ERR"):
                check_reply(body)
                self._replies.put(body)
            elif head == "EV":
                micros, fw_kind, data = parse_event_body(body)
                temp = data.pop("temp_cx100", None)
                if temp is not None:
                    if not isinstance(temp, int):
                        raise ProtocolError(f"temp_cx100={temp!r} is not an integer")
                    data["temp_fw_c"] = temp / 100.0
                t_us = self._clock(micros)
                data["micros"] = micros
                data["t_host_s"] = now
                self._events.put(Event(t_us * 1e-6, "device", event_kind(fw_kind, data), data))
            elif head == "T":
                self._telemetry_line(body, now)
            else:
                self.stats.info.append(body)
                del self.stats.info[:-50]
        except (ProtocolError, ValueError, TypeError, OverflowError) as exc:
            self._bad(line, str(exc)[:60], self._stream_of(body))

    def _forget_bad_events(self) -> None:
        """Drop queued malformed-event markers (still counted in ``stats.bad_lines``)."""
        keep = []
        while True:
            try:
                e = self._events.get_nowait()
            except queue.Empty:
                break
            if not isinstance(e, _Bad):
                keep.append(e)
        for e in keep:
            self._events.put(e)

    def _telemetry_line(self, body: str, now: float) -> None:
        p = body.split()
        if len(p) != 7 or not all(is_int(x) for x in p[1:]):
            raise ProtocolError("not a telemetry line")
        seq, micros, adc, q, temp, drive = (int(x) for x in p[1:])
        self.stats.telemetry_dropped_device += self.seq(seq)
        t = Telemetry(seq, self._clock(micros) * 1e-6, adc, q, temp / 100.0, drive, now)
        with self._tcond:
            self._telemetry.append(t)
            if len(self._telemetry) > self._telemetry_max:
                self._telemetry.popleft()
                self.stats.telemetry_dropped_host += 1
            self._tcond.notify_all()

    def _check(self) -> None:
        if self.error is not None:
            raise self.error

    # ------------------------------------------------------------------ API
    def send_raw(self, data: bytes) -> None:
        """Write bytes as they are (tests, or a line built elsewhere)."""

        self._check()
        try:
            self._port.write(data)
            self._port.flush()
        except _port_errors() as exc:
            raise self._fail(exc) from None

    def command(self, text: str, *, timeout_s: float = 1.0) -> Reply:
        """Send one command line and wait for its ``OK`` reply.

        Raises
        ------
        CommandError
            The device answered ``ERR``.
        DeviceError
            No reply within ``timeout_s`` (s), or the port went away.
        """
        with self._cmd_lock:
            self._check()
            while True:  # forget replies nobody waited for
                try:
                    if self._replies.get_nowait() is _CLOSED:
                        self._check()
                except queue.Empty:
                    break
            self.send_raw(frame(text))
            name = text.split()[0].upper() if text.split() else ""
            deadline = time.monotonic() + timeout_s
            while True:
                left = deadline - time.monotonic()
                try:
                    body = self._replies.get(timeout=max(left, 0.0)) if left > 0 else \
                        self._replies.get_nowait()
                except queue.Empty:
                    raise DeviceError(f"no reply to {name} from {self.url!r} within "
                                      f"{timeout_s:g} s") from None
                if body is _CLOSED:
                    self._check()
                if isinstance(body, _Bad):
                    raise body.error
                p = body.split()
                if p[0] == "ERR":
                    raise CommandError(text, int(p[1]), " ".join(p[2:]))
                if len(p) > 1 and p[1] == name:
                    return Reply(name, tuple(p[2:]))

    def get(self, key: str, **kw: Any) -> int:
        """``GET key`` → its integer value.

        Raises
        ------
        MalformedLineError
            The reply is not ``OK GET <key> <integer>``.
        """
        r = self.command(f"GET {key}", **kw)
        if len(r.fields) != 2 or r.fields[0].lower() != key.lower() or not is_int(r.fields[1]):
            self.stats.bad_lines += 1
            raise MalformedLineError(" ".join(("OK GET", *r.fields)),
                                     f"expected OK GET {key} <integer>")
        return int(r.fields[1])

    def set(self, key: str, value: int, **kw: Any) -> None:
        """``SET key value``."""
        self.command(f"SET {key} {int(value)}", **kw)

    def status(self, **kw: Any) -> dict[str, Any]:
        """``STATUS`` fields (``t`` also converted to unwrapped seconds as ``t_s``)."""
        r = self.command("STATUS", **kw)
        v = r.values()
        bad = [k for k, x in v.items() if not isinstance(x, int)]
        if bad or len(v) != len(r.fields):
            self.stats.bad_lines += 1
            raise MalformedLineError(" ".join(("OK STATUS", *r.fields)),
                                     "expected key=<integer> fields")
        if "t" in v:
            if not 0 <= v["t"] < MICROS_WRAP:
                self.stats.bad_lines += 1
                raise MalformedLineError(" ".join(("OK STATUS", *r.fields)),
                                         "t is not a 32-bit micros() value")
            v["t_s"] = self._clock(v["t"]) * 1e-6
        return v

    def next_event(self, timeout_s: float | None = None) -> Event | None:
        """The next event, or ``None`` after ``timeout_s`` (s; ``None`` waits for ever)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            self._check()
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            try:
                e = self._events.get(timeout=left)
            except queue.Empty:
                return None
            if e is _CLOSED:
                self._check()
            if isinstance(e, _Bad):
                if self.on_malformed is None:
                    raise e.error
                self.on_malformed(e.error)
                continue
            return e

    def events(self, timeout_s: float | None = None) -> Iterator[Event]:
        """Iterate over events; stops after ``timeout_s`` (s) without one."""
        while True:
            e = self.next_event(timeout_s)
            if e is None:
                return
            yield e

    def wait_event(self, *kinds: str, timeout_s: float, fw_kind: str | None = None
                   ) -> tuple[Event | None, list[Event]]:
        """Wait for an event of one of ``kinds`` (or firmware kind ``fw_kind``); returns it
        (``None`` on timeout) and every event seen on the way, itself included."""
        seen: list[Event] = []
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None, seen
            e = self.next_event(left)
            if e is None:
                return None, seen
            seen.append(e)
            if e.kind in kinds or (fw_kind is not None and e.data.get("event") == fw_kind):
                return e, seen

    def telemetry(self, timeout_s: float | None = None) -> Telemetry | None:
        """The oldest unread telemetry line, or ``None`` after ``timeout_s`` (s)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            with self._tcond:
                while not self._telemetry:
                    self._check()
                    left = None if deadline is None else deadline - time.monotonic()
                    if left is not None and left <= 0:
                        return None
                    self._tcond.wait(left)
                t = self._telemetry.popleft()
            if not isinstance(t, _Bad):
                return t
            if self.on_malformed is None:
                raise t.error
            self.on_malformed(t.error)

    def clear_telemetry(self) -> None:
        """Forget unread telemetry."""
        with self._tcond:
            self._telemetry.clear()
