"""An emulated Nano on a serial port: the real sketch in simavr driving the behavioural board,
its UART exposed as a pseudo-terminal or a TCP socket (``reflexsim serve``).

:class:`EmulatedNano` is the co-simulation of :mod:`.cosim` run open-ended, in slices, with
host bytes fed into the MCU's UART as they arrive and its lines handed out as they are
complete. The board is one-shot (one object, released once), so each placement of an object
starts a new board *session* at the current time: a fresh :class:`~reflexsim.engine.Simulator`
brought up to now, with the bead temperature of the previous session carried over and the
MCU's current pin levels applied, and the object's contact scheduled after
``contact_delay_s``. By default the firmware's ``EV ... grip`` line places the object (the
emulated board starts closed on it; the closing motion is not modelled).

Pacing: :func:`serve` keeps simulated time at or behind the wall clock (``speed`` × real
time), or runs as fast as it can (``fast``). The co-simulation currently runs at about half
real time on a 2-core machine, so both modes are often the same; ``STATUS``'s ``t`` tells the
device time either way.
"""

from __future__ import annotations

import math
import os
import pty
import selectors
import signal
import socket
import sys
import time
import tty
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, cast

import numpy as np

from ..blocks.gripper import ObjectContact
from ..board import ReflexBoard, paper_board
from ..device import ProtocolError, parse_event_body, unframe
from ..engine import Simulator
from ..events import Event, EventLog, JsonlWriter
from ..params import BoardParams, check_runnable, field_spec
from ..validation import ParameterError
from .control import CONTROL_HELP
from .cosim import FirmwareBrain
from .simavr import pin_id

__all__ = ["Scenario", "EmulatedNano", "PtyPort", "TcpPort", "serve", "CONTROL_HELP",
           "SLICE_S", "SCENARIO_FIELDS", "check_scenario_value", "scenario_board",
           "READ_MAX_BYTES", "PIN_MAP_GRACE_S", "HOT_RESTART_WARNING"]

#: Simulated time (s) advanced between two looks at the serial port: 2 ms is about 23
#: bytes at 115200 Bd, well inside the UART's 64-byte FIFO.
SLICE_S = 2e-3
#: Bead temperatures this close below the comparator's trip level are not carried into a
#: new session (the new board could not see the crossing); it starts at ambient instead.
TRIP_GUARD_K = 0.05
#: Told once when a session change found the bead that hot (a real bead would cool on from
#: there, in air, and keep the comparator tripped until it falls below the release level).
HOT_RESTART_WARNING = ("an object was placed or removed while the bead was at or above the "
                       "comparator's trip: the new session starts the bead at ambient (the "
                       "emulator cannot carry a tripped comparator into it); wait for the "
                       "bead to cool below the trip before the next placement for faithful "
                       "timing")
#: Device time (s) after which an ``[mcu]`` output the firmware has not made an output is
#: reported (setup() has long run by then; the project's sketch sets its pins in its
#: first millisecond).
PIN_MAP_GRACE_S = 1.0
#: The emulator keeps the firmware's pin changes and ADC samples of the last this many
#: seconds (the firmware samples at 1 kHz: an open-ended session grew by about 600 MB per
#: simulated hour, 30 MB with the window, its events), trimmed once the samples pass
#: :data:`HISTORY_SAMPLES`.
HISTORY_S = 10.0
HISTORY_SAMPLES = 40_000
#: Host bytes taken from the port per slice at most: a blast is read (and, beyond the UART
#: queue, dropped) quickly instead of waiting in the kernel.
READ_MAX_BYTES = 1 << 16

#: Scenario fields of :class:`Scenario` and the :class:`~reflexsim.params.ScenarioParams`
#: field whose declared unit and range they obey.
SCENARIO_FIELDS = {"object_temp_c": "scenario.object_temp_c",
                   "ambient_c": "scenario.ambient_c",
                   "contact_delay_s": "scenario.contact_s"}


def scenario_board(board: BoardParams, sc: Scenario, *, contact_at_s: float | None = 0.0,
                   now_s: float = 0.0) -> BoardParams:
    """``board`` running scenario ``sc`` (object placed, contact at ``contact_at_s``; ``None``:
    no object), validated with every cross-part rule (e.g. an ambient that would trip the
    comparator at rest is a :class:`~reflexsim.validation.ParameterError`)."""
    obj = sc.ambient_c if contact_at_s is None else sc.object_temp_c
    scen = replace(board.scenario, ambient_c=sc.ambient_c, object_temp_c=obj,
                   contact_s=0.0 if contact_at_s is None else contact_at_s,
                   duration_s=max(board.scenario.duration_s, now_s + 1.0))
    return check_runnable(replace(board, scenario=scen))


def check_scenario_value(name: str, value: float) -> float:
    """``value`` if it is a valid ``name`` (a :data:`SCENARIO_FIELDS` key), else
    :class:`~reflexsim.validation.ParameterError` naming it, its unit and range."""
    field_spec(SCENARIO_FIELDS[name]).check(name, value)
    return float(value)


@dataclass(frozen=True, slots=True)
class Scenario:
    """What the emulated bench does with the next object."""

    object_temp_c: float
    ambient_c: float
    contact_delay_s: float
    grip_places: bool = True

    def __post_init__(self) -> None:
        for name in SCENARIO_FIELDS:
            check_scenario_value(name, getattr(self, name))


class EmulatedNano:
    """The sketch in simavr as the brain of the behavioural board, run open-ended.

    Parameters
    ----------
    board : BoardParams
        Board figures (the firmware must be built from the same, see ``build_firmware``).
    elf : path
        Firmware ELF.
    scenario : Scenario
        Object and ambient temperatures, contact delay.
    """

    def __init__(self, board: BoardParams, elf: str | Path, scenario: Scenario) -> None:
        self.board = board
        self.scenario = scenario
        self.brain = FirmwareBrain(elf, board)
        self.brain.t_end_s = math.inf
        self.sessions = 0
        #: Events appended since the last :meth:`take_events` (None: not streaming).
        self._fresh: list[Event] | None = None
        #: Whether the events of ended sessions are kept (for :meth:`all_events`).
        self.keep_sessions = True
        self.board_events: list = []
        #: Session changes (place, remove) that found the bead at or above the comparator's
        #: trip and restarted it at ambient (a new board cannot start tripped).
        self.restarted_hot = 0
        self.sim = self._new_session(None)
        self.brain.start(self.sim)
        self._out: list[bytes] = []
        #: Messages about things the emulator refused while running (for the control output).
        self.errors: list[str] = []
        self._warned: set[str] = set()

    # ---------------------------------------------------------------- sessions
    @property
    def t_s(self) -> float:
        """Device time (s)."""
        return self.sim.t_s

    def bead_temp_c(self) -> float:
        """Bead temperature (°C) now."""
        return float(self.sim.value("temp")[0])

    def _new_session(self, contact_at_s: float | None) -> Simulator:
        """A new board at the current time; ``None``: no object (ambient-temperature)."""
        old = getattr(self, "sim", None)
        now = old.t_s if old is not None else 0.0
        p = scenario_board(self.board, self.scenario, contact_at_s=contact_at_s, now_s=now)
        # no object: the finger is in air (the bead cools with the air's time constant),
        # not against an ambient-temperature object
        board = paper_board(p) if contact_at_s is not None else ReflexBoard(
            p, extra_parts=(ObjectContact("contact", math.inf, p.scenario.ambient_c),))
        sim = Simulator(board, record=False)
        for e in sim.events:  # emitted while it was built (a contact at t = 0)
            self._on_event(e)
        sim.events.subscribe(self._on_event)  # before it runs up to now: all its events
        sim.search_horizon_s = now + 1.0
        if now > 0.0:
            sim.advance_to(now)
        if old is not None:
            if self.keep_sessions:
                self.board_events.extend(old.events)
            temp = float(old.value("temp")[0])
            if temp < cast(ReflexBoard, sim.board).t_trip_c - TRIP_GUARD_K:
                sim.reanchor("temp", np.array([temp]))
            else:
                self.restarted_hot += 1
            for pin, name in self.brain.pin_map.items():
                sim.set_pin(name, self._pin_now(pin))
        self.sessions += 1
        return sim

    def _pin_now(self, pin: str) -> bool:
        """Level an MCU pin drives its board input with now: the watched level (follows
        Timer0's PWM), else the PORT register of a digitalWrite pin; a pin that is an input
        (before the sketch drives it, or after a reset) leaves the board's undriven level."""
        m = self.brain.mcu
        if not m.is_output(pin) and self.brain.undriven:
            return self.brain.undriven[self.brain.pin_map[pin]]
        level = m.pin_level(pin)
        if level < 0:
            port, bit = pin_id(pin)
            level = m.port_state("BCD"[port])[0] >> bit & 1
        return bool(level)

    def place(self, delay_s: float | None = None) -> None:
        """Place an object now; thermal contact after ``delay_s`` (s)."""
        d = self.scenario.contact_delay_s if delay_s is None else \
            check_scenario_value("contact_delay_s", delay_s)
        self.sim = self._new_session(self.sim.t_s + d)

    def remove(self) -> None:
        """Take the object away."""
        self.sim = self._new_session(None)

    # ---------------------------------------------------------------- I/O and time
    def feed(self, data: bytes) -> None:
        """Host bytes into the MCU's UART now; what the UART queue cannot hold is dropped and
        counted (:attr:`uart_dropped`)."""
        if data:
            self.brain.mcu.uart_send(data)

    @property
    def uart_dropped(self) -> int:
        """Host bytes dropped so far because the UART queue was full."""
        return self.brain.mcu.uart_dropped

    def take_output(self) -> bytes:
        """Complete lines the firmware has written since the last call (CR LF each)."""
        out, self._out = b"".join(self._out), []
        return out

    def _collect_lines(self) -> bool:
        """Move finished UART lines to the output; True if one asked to place the object."""
        placed = False
        lines = self.brain.lines
        for _, line in lines:
            self._out.append(line.encode("latin-1") + b"\r\n")
            if self.scenario.grip_places and line.startswith("EV "):
                try:
                    _, kind, _ = parse_event_body(unframe(line))
                except ProtocolError:
                    continue
                if kind == "grip":
                    placed = True
        lines.clear()
        return placed

    def advance(self, t_end_s: float) -> None:
        """Run board and MCU together up to ``t_end_s`` (s)."""
        ctl = self.brain
        while self.sim.t_s < t_end_s:
            sim = self.sim
            sim.search_horizon_s = max(sim.search_horizon_s, t_end_s + 1.0)
            # As engine.run: the MCU is told a bound on the board's next event where that
            # is cheaper to know (the motor under PWM), and asked again past it.
            t_int, exact = sim.next_event_or_bound_s(t_end_s)
            while True:
                lim = min(t_int, t_end_s)
                t_ctl = ctl.next_action_s(sim, lim)
                if exact or t_ctl <= lim or t_int >= t_end_s:
                    break
                t_int, exact = sim.next_event_or_bound_s(t_end_s)
            if t_ctl <= lim:
                sim.advance_to(max(t_ctl, sim.t_s))
                ctl.act(sim)
            else:
                sim.advance_to(lim)
            if len(ctl.adc_log) > HISTORY_SAMPLES:
                ctl.forget_before(sim.t_s - HISTORY_S)
            if self._collect_lines():
                try:
                    self.place()
                except ParameterError as exc:  # the session goes on with the old board
                    self.errors.append(f"error: object not placed: {exc}")

    def new_warnings(self) -> list[str]:
        """What makes the emulation only partly faithful, each line once: Timer1/Timer2 PWM
        on a bridge pin, a UART at another baud rate than ``[mcu] uart_baud``, an MCU that
        stopped for good, a placement or removal with the bead tripped
        (:data:`HOT_RESTART_WARNING`), and (after :data:`PIN_MAP_GRACE_S`) ``[mcu]``
        outputs never made outputs (:meth:`~reflexsim.mcu.cosim.FirmwareBrain.run_warnings`)."""
        b = self.brain
        lines = b.timer_pwm_warnings() + b.uart_warnings() + b.reset_warnings(count=False)
        if b.frozen is not None:
            lines.append(b.frozen[1])
        if self.restarted_hot:
            lines.append(HOT_RESTART_WARNING)
        if self.t_s >= PIN_MAP_GRACE_S:
            lines += b.pin_map_warnings()
        new = [w for w in lines if w not in self._warned]
        self._warned.update(new)
        return new

    def all_events(self) -> EventLog:
        """Board and firmware events of every session so far (of the current one only, once
        :meth:`start_streaming` was called with ``keep_sessions=False``)."""
        return EventLog([*self.board_events, *self.sim.events])

    def _on_event(self, event: Event) -> None:
        if self._fresh is not None:
            self._fresh.append(event)

    def start_streaming(self, *, keep_sessions: bool = False) -> None:
        """Hand every event from now on to :meth:`take_events`, whose first batch is the
        events so far (:meth:`all_events`). With ``keep_sessions`` False, the events of
        sessions that end are no longer kept in memory (the stream has them): :meth:`all_events`
        then holds the current session's only, and memory no longer grows with the sessions."""
        self._fresh = list(self.all_events())
        self.keep_sessions = keep_sessions
        if not keep_sessions:
            self.board_events = []

    def stop_streaming(self) -> None:
        """Stop handing events to :meth:`take_events` (and drop those not taken)."""
        self._fresh = None

    def take_events(self) -> list[Event]:
        """Events appended since the last call (in the order they were decided: a firmware
        event is appended when its UART line ends, its time is when the sketch stamped it)."""
        fresh = self._fresh or []
        if self._fresh is not None:
            self._fresh = []
        return fresh

    def status_line(self) -> str:
        """One line describing the emulator's state."""
        sc = self.scenario
        return (f"status t_s={self.t_s:.6f} bead_c={self.bead_temp_c():.3f} "
                f"object_c={sc.object_temp_c:g} ambient_c={sc.ambient_c:g} "
                f"contact_delay_s={sc.contact_delay_s:g} grip_places={int(sc.grip_places)} "
                f"sessions={self.sessions} uart_rx_dropped={self.uart_dropped}")

    def control(self, line: str) -> str:
        """Apply one control line (see :data:`CONTROL_HELP`); returns the reply."""
        p = line.split()
        if not p:
            return ""
        cmd, args = p[0].lower(), p[1:]
        try:
            if cmd in ("object", "ambient", "contact_delay") and len(args) == 1:
                field = {"object": "object_temp_c", "ambient": "ambient_c",
                         "contact_delay": "contact_delay_s"}[cmd]
                v = check_scenario_value(field, _number(cmd, args[0]))
                new = replace(self.scenario, **{field: v})  # type: ignore[arg-type]
                scenario_board(self.board, new)  # cross-part rules, before it is taken
                self.scenario = new
            elif cmd == "place" and len(args) <= 1:
                self.place(_number("place", args[0]) if args else None)
            elif cmd == "remove" and not args:
                self.remove()
            elif cmd == "grip_places" and len(args) == 1 and args[0] in ("on", "off"):
                self.scenario = replace(self.scenario, grip_places=args[0] == "on")
            elif cmd == "status" and not args:
                return self.status_line()
            elif cmd == "help":
                return CONTROL_HELP.replace("\n", " | ")
            else:
                return f"error: unknown control line {line.strip()!r} (try: help)"
        except ValueError as exc:  # ParameterError included: the session goes on
            return f"error: {exc}"
        return f"ok {line.strip()}"


def _close_quietly(writer: JsonlWriter) -> None:
    try:
        writer.close()
    except OSError:
        pass


def _number(what: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{what}: {text[:40]!r} is not a number") from None


class PtyPort:
    """A pseudo-terminal: the client opens :attr:`path` like a USB serial port."""

    def __init__(self) -> None:
        self.master, self._slave = pty.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: bytes as on a UART
        self.path = os.ttyname(self._slave)
        os.set_blocking(self.master, False)
        self.url = self.path
        self.dropped = 0

    def fileno(self) -> int:
        return self.master

    def read(self) -> bytes:
        chunks: list[bytes] = []
        n = 0
        while n < READ_MAX_BYTES:
            try:
                c = os.read(self.master, 4096)
            except (BlockingIOError, OSError):
                break
            if not c:
                break
            chunks.append(c)
            n += len(c)
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        try:
            n = os.write(self.master, data)
        except (BlockingIOError, OSError):
            n = 0
        self.dropped += len(data) - n  # nobody reading: a UART's bytes are lost too

    def close(self) -> None:
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


class TcpPort:
    """A TCP socket for pyserial's ``socket://host:port`` (one client at a time)."""

    def __init__(self, port: int, host: str = "127.0.0.1") -> None:
        self._lsock = socket.create_server((host, port))
        self._lsock.setblocking(False)
        self.host, self.port = self._lsock.getsockname()[:2]
        self.url = f"socket://{self.host}:{self.port}"
        self._conn: socket.socket | None = None
        self.dropped = 0
        self.refused = 0

    def fileno(self) -> int:
        return (self._conn or self._lsock).fileno()

    def read(self) -> bytes:
        if self._conn is None:
            try:
                self._conn, _ = self._lsock.accept()
                self._conn.setblocking(False)
                self._conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            except BlockingIOError:
                return b""
        self._refuse_others()
        try:
            data = self._conn.recv(READ_MAX_BYTES)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:  # the client went away: wait for the next one
            self._conn.close()
            self._conn = None
        return data

    def _refuse_others(self) -> None:
        """A serial port has one user: a second client is closed at once (its pyserial
        sees the port go away) instead of waiting unanswered."""
        try:
            extra, _ = self._lsock.accept()
        except (BlockingIOError, OSError):
            return
        extra.close()
        self.refused += 1

    def write(self, data: bytes) -> None:
        if self._conn is None:
            self.dropped += len(data)
            return
        try:
            n = self._conn.send(data)
        except (BlockingIOError, OSError):
            n = 0
        self.dropped += len(data) - n

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()
        self._lsock.close()


def serve(nano: EmulatedNano, port: PtyPort | TcpPort, *, fast: bool = False,
          speed: float = 1.0, duration_s: float = math.inf, control: IO[str] | None = None,
          out: IO[str] | None = None, events_path: str | Path | None = None,
          quit_on_eof: bool = False) -> int:
    """Run ``nano`` behind ``port`` until SIGINT/SIGTERM, ``quit`` or ``duration_s``.

    The first line on ``out`` is the port's URL (pty path or ``socket://host:port``);
    control lines are read from ``control`` (see :data:`CONTROL_HELP`), replies go to ``out``.
    With ``events_path``, the board's and the firmware's events of every session are streamed
    there as JSON Lines (created or truncated now): each served step's new events, sorted by
    time, flushed at once (a killed serve loses none of them; see :class:`JsonlWriter` for a
    power cut); the events of ended sessions are not kept in memory. A firmware event is
    written when its UART line ends, so it can follow board events of the last few ms
    (:meth:`EmulatedNano.take_events`). Returns the exit code (0, or 2 if the events could not
    be written).

    What ends it: SIGINT or SIGTERM, a ``quit`` control line, ``duration_s``, a reply or
    warning it cannot print (``out`` closed), or the end of the process (SIGKILL: the events
    written so far stay). The end of the control input (its pipe closed, as when the process
    that started the serve dies) ends it only with ``quit_on_eof``; otherwise the port stays
    served until one of those.
    """
    out = sys.stdout if out is None else out  # (at call time: a redirected stdout)
    writer: JsonlWriter | None = None
    if events_path is not None:
        try:
            writer = JsonlWriter(events_path)
        except OSError as exc:  # checked writable before; it may still fail
            print(f"reflexsim: error: --events {events_path}: {exc.strerror or exc}",
                  file=sys.stderr, flush=True)
            port.close()
            return 2
    code = 0

    def _stream() -> None:
        nonlocal writer, code
        if writer is None:
            return
        try:
            writer.write(nano.take_events())
        except OSError as exc:  # a full disk: the serve goes on, the file stops here
            print(f"reflexsim: error: --events {events_path}: {exc.strerror or exc} "
                  f"(stopped writing after {writer.written} events)",
                  file=sys.stderr, flush=True)
            nano.stop_streaming()
            _close_quietly(writer)
            writer, code = None, 2

    if writer is not None:
        nano.start_streaming()
        _stream()
    stop = {"flag": False}

    def _stop(signum: int, frame: object) -> None:
        stop["flag"] = True

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    sel = selectors.DefaultSelector()
    ctl_buf = ""
    if control is not None:
        try:
            os.set_blocking(control.fileno(), False)
            sel.register(control.fileno(), selectors.EVENT_READ, "control")
        except (OSError, ValueError):  # /dev/null or a file: epoll refuses it, nothing to read
            pass
    print(port.url, file=out, flush=True)
    wall0, t0 = time.monotonic(), nano.t_s
    try:
        while not stop["flag"] and nano.t_s < duration_s:
            nano.feed(port.read())
            if fast:
                target = nano.t_s + SLICE_S
            else:
                target = min(nano.t_s + SLICE_S, t0 + (time.monotonic() - wall0) * speed)
            target = min(target, duration_s)
            wait = 0.0 if target > nano.t_s else min(SLICE_S, (nano.t_s - target) / speed
                                                      + 1e-4)
            for key, _ in sel.select(timeout=wait):
                if key.data != "control":
                    continue
                try:
                    chunk = os.read(key.fd, 4096).decode(errors="replace")
                except BlockingIOError:
                    chunk = None
                if chunk == "":  # EOF: no more control input
                    sel.unregister(key.fd)
                    stop["flag"] = stop["flag"] or quit_on_eof
                    continue
                ctl_buf += chunk or ""
                *lines, ctl_buf = ctl_buf.split("\n")
                for line in lines:
                    if line.strip().lower() == "quit":
                        stop["flag"] = True
                        continue
                    reply = nano.control(line)
                    if reply:
                        print(reply, file=out, flush=True)
            if target > nano.t_s:
                nano.advance(target)
                data = nano.take_output()
                if data:
                    port.write(data)
                for msg in nano.errors:
                    print(msg, file=out, flush=True)
                nano.errors.clear()
                for msg in nano.new_warnings():
                    print(f"warning: {msg}", file=out, flush=True)
            _stream()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        sel.close()
        port.close()
        if writer is not None:
            _stream()
            try:
                writer.close()
            except OSError as exc:
                print(f"reflexsim: error: --events {events_path}: {exc.strerror or exc}",
                      file=sys.stderr, flush=True)
                code = 2
    print(f"stopped at t_s={nano.t_s:.6f} sessions={nano.sessions} "
          f"bytes_dropped={port.dropped} uart_rx_dropped={nano.uart_dropped}",
          file=sys.stderr, flush=True)
    return code
