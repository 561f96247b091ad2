"""The one event record and the event stream.

Every producer (behavioural engine, co-simulation, the real or emulated device over serial)
writes :class:`Event` records of the kinds in :data:`KINDS`; consumers (race, learning loop,
plots) read them. JSON Lines is the exchange format.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["Event", "EventLog", "KINDS", "JsonlWriter", "FSYNC_INTERVAL_S"]

#: Wall-clock seconds between two ``fsync`` of a :class:`JsonlWriter` at most: every line is
#: flushed to the kernel at once (a killed process loses none); a power cut loses at most
#: this much of the latest lines.
FSYNC_INTERVAL_S = 1.0

#: Event kinds and what they mean.
KINDS: dict[str, str] = {
    "contact.start": "the finger starts touching the object",
    "contact.end": "the finger stops touching the object (it was released)",
    "comparator.trip": "comparator output starts to fall (divider above the reference)",
    "comparator.release": "comparator output starts to rise (divider below release level)",
    "monostable.fire": "555 latch set: Q goes high",
    "monostable.end": "555 latch reset by its threshold: the pulse ends",
    "monostable.reset": "555 RESET pin pulled low by the microcontroller",
    "monostable.reset_release": "555 RESET pin released by the microcontroller",
    "override.on": "reflex override gates take the bridge inputs",
    "override.off": "bridge inputs back under microcontroller control",
    "reflex.fired": "the reflex drove the gripper open: the learning loop's pain label",
    "bridge.state": "H-bridge output state changed (forward, reverse, coast, brake); "
                    "by: 'mcu' (its commands) or 'reflex' (Q / Q-bar overriding them)",
    "brain.detect": "firmware decided the object is hot",
    "brain.clear": "firmware decided the object is no longer hot",
    "brain.reflex_sensed": "firmware saw Q high on its sense input",
    "brain.release_sensed": "firmware saw its release sensor rise (the fingers cleared)",
    "brain.release_cmd": "firmware commanded the gripper open",
    "brain.stop_cmd": "firmware stopped driving the gripper",
    "brain.log": "a firmware log line with no typed meaning",
    "release.clear": "the finger gap cleared the object: it is released",
    "motor.stall": "the fingers reached an end stop",
}


@dataclass(frozen=True, slots=True)
class Event:
    """One event.

    Parameters
    ----------
    t_s : float
        Time (s) on the simulation's (or device's) time base.
    source : str
        Producer: ``"board"``, ``"brain"``, ``"firmware"``, ``"device"``, ...
    kind : str
        One of :data:`KINDS` (others are allowed for extensions, prefixed ``x.``).
    data : mapping
        JSON-serialisable details (values in SI units, names with units).
    """

    t_s: float
    source: str
    kind: str
    data: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.t_s, int | float) or not math.isfinite(self.t_s):
            raise ValueError(f"event time must be a finite number of seconds, got {self.t_s!r}")
        if self.kind not in KINDS and not self.kind.startswith("x."):
            raise ValueError(f"unknown event kind {self.kind!r}; known: {', '.join(KINDS)}")

    def to_json(self) -> str:
        """One JSON object (a JSON Lines line, without the newline)."""
        return json.dumps({"t_s": self.t_s, "source": self.source, "kind": self.kind,
                           "data": dict(self.data)}, sort_keys=True, allow_nan=False)

    @classmethod
    def from_json(cls, line: str) -> Event:
        """Parse a line written by :meth:`to_json`."""
        try:
            obj = json.loads(line)
            return cls(float(obj["t_s"]), str(obj["source"]), str(obj["kind"]),
                       dict(obj.get("data", {})))
        except (json.JSONDecodeError, KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f"not an event line: {line[:80]!r} ({exc})") from None


class EventLog:
    """An ordered stream of :class:`Event` (kept sorted by time, stable for equal times)."""

    __slots__ = ("_events", "_kinds", "_listeners")

    def __init__(self, events: Iterable[Event] = ()) -> None:
        self._events: list[Event] = sorted(events, key=lambda e: e.t_s)
        self._kinds: set[str] = {e.kind for e in self._events}
        self._listeners: list[Callable[[Event], None]] = []

    def subscribe(self, listener: Callable[[Event], None]) -> None:
        """Call ``listener(event)`` with every event appended from now on, in the order they
        are appended (which is not always time order: see :meth:`append`)."""
        self._listeners.append(listener)

    def append(self, event: Event) -> None:
        """Add an event; out-of-order times are inserted in place."""
        ev = self._events
        self._kinds.add(event.kind)
        if ev and event.t_s < ev[-1].t_s:
            i = len(ev)
            while i > 0 and ev[i - 1].t_s > event.t_s:
                i -= 1
            ev.insert(i, event)
        else:
            ev.append(event)
        for listener in self._listeners:
            listener(event)

    def emit(self, t_s: float, source: str, kind: str, **data: Any) -> Event:
        """Create, append and return an event."""
        e = Event(float(t_s), source, kind, data)
        self.append(e)
        return e

    def __iter__(self) -> Iterator[Event]:
        return iter(self._events)

    def __len__(self) -> int:
        return len(self._events)

    def __getitem__(self, i: int) -> Event:
        return self._events[i]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, EventLog) and self._events == other._events

    def of_kind(self, *kinds: str) -> list[Event]:
        """Events whose kind is one of ``kinds``."""
        return [e for e in self._events if e.kind in kinds]

    def first(self, kind: str, after_s: float = -math.inf) -> Event | None:
        """The first event of ``kind`` at or after ``after_s``, or ``None``."""
        return next((e for e in self._events if e.kind == kind and e.t_s >= after_s), None)

    def has(self, kind: str) -> bool:
        """Whether any event of ``kind`` occurred."""
        return kind in self._kinds

    def merged(self, other: Iterable[Event]) -> EventLog:
        """A new log with the events of both (one time base assumed)."""
        return EventLog([*self._events, *other])

    def to_jsonl(self, path: str | Path | None = None) -> str:
        """JSON Lines text; also written to ``path`` if given."""
        text = "".join(e.to_json() + "\n" for e in self._events)
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @classmethod
    def from_jsonl(cls, text: str) -> EventLog:
        """Parse JSON Lines text (blank lines ignored)."""
        return cls(Event.from_json(line) for line in text.splitlines() if line.strip())


class JsonlWriter:
    """Events streamed to a JSON Lines file as they come (the lines :meth:`EventLog.to_jsonl`
    writes), each batch sorted by time and flushed to the kernel at once.

    Parameters
    ----------
    path : path
        File, created or truncated now.
    fsync_interval_s : float
        Wall-clock seconds (s) between two ``os.fsync`` at most (a power cut loses at most
        the lines of this long); ``math.inf``: never.
    clock : callable
        Wall clock (s), injectable for tests.

    Raises
    ------
    OSError
        If the file cannot be opened.
    """

    def __init__(self, path: str | os.PathLike, *, fsync_interval_s: float = FSYNC_INTERVAL_S,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.path = path
        self._f = open(path, "w", encoding="utf-8")  # closed by close()
        self._clock = clock
        self._fsync_interval_s = fsync_interval_s
        self._synced_at = clock()
        #: Lines written so far.
        self.written = 0

    def write(self, events: Iterable[Event]) -> int:
        """Write ``events`` (sorted by time, stable) and flush; returns how many.

        Raises
        ------
        OSError
            If the file cannot be written (a full disk, a vanished mount).
        """
        batch = sorted(events, key=lambda e: e.t_s)
        if batch:
            self._f.write("".join(e.to_json() + "\n" for e in batch))
            self._f.flush()
            self.written += len(batch)
            now = self._clock()
            if now - self._synced_at >= self._fsync_interval_s:
                self._sync(now)
        return len(batch)

    def _sync(self, now: float) -> None:
        try:
            os.fsync(self._f.fileno())
        except OSError:  # a pipe or character device (/dev/stdout): nothing to sync
            pass
        self._synced_at = now

    def close(self) -> None:
        """Flush, sync and close (idempotent)."""
        if self._f.closed:
            return
        try:
            self._f.flush()
            self._sync(self._clock())
        finally:
            self._f.close()
