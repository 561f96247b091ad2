"""``reflexsim serve --events`` streams: a killed serve keeps every event decided before the
kill, a normal exit writes the events of the in-process emulator; the stream over any
placements equals the log kept in memory."""

from __future__ import annotations

import io
import json
import signal
import subprocess
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.events import Event, EventLog, JsonlWriter
from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.serve import SLICE_S, EmulatedNano, PtyPort, Scenario, serve
from reflexsim.params import BoardParams, with_value

from ..childproc import serve_argv, spawn, stop

#: Short trials as the bench tests run them: the bead cools in 0.3 s, contact 50 ms after
#: the placement.
TAU_AIR_S = 0.3
CONTACT_DELAY_S = 0.05
SERVE_ARGS = ["--pty", "--fast", "--place-now", "--set", f"thermal.tau_air_s={TAU_AIR_S}",
              "--contact-delay", str(CONTACT_DELAY_S)]
#: The serve is killed at the first ``status`` at or past this device time (s): the
#: reflex fires about 0.59 s after the placement (60 °C object), the session goes on.
KILL_AFTER_S = 0.8
#: Device time (s) of the reference run: past the kill whatever the status loop overshoots.
REFERENCE_S = 2.0
#: Longest wait (s) for a build (clean cache, 2 busy cores) plus the run up to the kill.
DEADLINE_S = 180.0


def _board() -> BoardParams:
    return with_value(BoardParams(), "thermal.tau_air_s", TAU_AIR_S)


@pytest.fixture(scope="module")
def elf() -> Path:
    """The ELF ``serve`` builds for these figures (the same content-hashed cache)."""
    return build_firmware(_board()).elf


def _decided_at(e: Event) -> float:
    """Device time (s) at which the emulator appends ``e``: a firmware event when its UART
    line ends, a board event at its own time."""
    return float(e.data["uart_t_s"]) if e.source == "firmware" else e.t_s


def _reference_lines(tmp_path: Path) -> list[str]:
    """The events file of a serve that exits normally after :data:`REFERENCE_S`."""
    path = tmp_path / "reference.jsonl"
    proc = spawn(serve_argv(*SERVE_ARGS, "--no-control", "--duration", str(REFERENCE_S),
                            "--events", str(path)),
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _, err = proc.communicate(timeout=DEADLINE_S)
    finally:
        stop(proc, signal.SIGKILL)
    assert proc.returncode == 0, err
    return path.read_text(encoding="utf-8").splitlines(keepends=True)


def test_sigkill_keeps_every_event_decided_before_it(elf, tmp_path):
    """Before: the file was written on exit only, a SIGKILL lost the whole session."""
    path = tmp_path / "killed.jsonl"
    proc = spawn(serve_argv(*SERVE_ARGS, "--events", str(path)), stdin=subprocess.PIPE,
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().startswith("/dev/pts/"), proc.stderr.read()
        t_s = 0.0
        # Paced by the serve itself: each status is answered within one 2 ms slice.
        while t_s < KILL_AFTER_S or "reflex.fired" not in path.read_text(encoding="utf-8"):
            proc.stdin.write("status\n")
            proc.stdin.flush()
            reply = proc.stdout.readline()
            assert reply.startswith("status t_s="), (reply, proc.stderr.read())
            t_s = float(reply.split()[1].split("=")[1])
            assert t_s < REFERENCE_S, "the reflex did not fire in the device time expected"
        proc.send_signal(signal.SIGKILL)
        assert proc.wait(timeout=DEADLINE_S) == -signal.SIGKILL
    finally:
        stop(proc, signal.SIGKILL)
    text = path.read_text(encoding="utf-8")
    assert text.endswith("\n")  # the last line is whole
    lines = text.splitlines(keepends=True)
    events = [Event.from_json(line) for line in lines]  # each line an event
    assert all(json.loads(line) for line in lines)
    ref = _reference_lines(tmp_path)
    # Deterministic (--fast: fixed slices): the killed file is the reference's beginning,
    # and holds every event the emulator had decided by the last status before the kill.
    assert lines == ref[:len(lines)]
    ref_events = [Event.from_json(line) for line in ref]
    before = [e for e in ref_events if _decided_at(e) < t_s]
    assert len(lines) >= len(before) > 0
    assert {"reflex.fired", "brain.reflex_sensed", "contact.start"} <= \
        {e.kind for e in events}


def test_normal_exit_writes_the_in_process_events(elf, tmp_path):
    """The file of a serve that ends at its --duration: the events of the emulator run in
    this process over the same slices (the log that was written on exit before)."""
    lines = _reference_lines(tmp_path)
    nano = EmulatedNano(_board(), elf, Scenario(60.0, 25.0, CONTACT_DELAY_S))
    nano.place()
    while nano.t_s < REFERENCE_S:
        nano.advance(min(nano.t_s + SLICE_S, REFERENCE_S))
    want = nano.all_events()
    got = EventLog.from_jsonl("".join(lines))
    assert [(e.t_s, e.kind) for e in got] == [(e.t_s, e.kind) for e in want]
    assert sorted(lines) == sorted(e.to_json() + "\n" for e in want)
    # Time order, except a firmware event: written when its UART line ends.
    times = [Event.from_json(line) for line in lines]
    for a, b in zip(times, times[1:], strict=False):
        assert b.t_s >= a.t_s or b.source == "firmware", (a, b)


@settings(max_examples=4, deadline=None, derandomize=True, database=None)
@given(obj_c=st.floats(45.0, 120.0), delay_s=st.floats(0.0, 0.2),
       actions=st.lists(st.tuples(st.integers(1, 150), st.sampled_from(["place", "remove"])),
                        min_size=1, max_size=4))
def test_stream_equals_the_log_kept_over_sessions(elf, obj_c, delay_s, actions):
    """Over placements and removals at any slice: what :meth:`take_events` hands out (and
    a :class:`JsonlWriter` writes) is every session's events, each once."""
    def run(nano: EmulatedNano, sink=None) -> None:
        nano.place()
        for slices, what in actions:
            for _ in range(slices):
                nano.advance(nano.t_s + SLICE_S)
                if sink is not None:
                    sink(nano.take_events())
            nano.control(what)
        nano.advance(nano.t_s + SLICE_S)
        if sink is not None:
            sink(nano.take_events())

    sc = Scenario(obj_c, 25.0, delay_s)
    kept = EmulatedNano(_board(), elf, sc)
    run(kept)
    streamed = EmulatedNano(_board(), elf, sc)
    streamed.start_streaming()
    with tempfile.TemporaryDirectory() as d:
        writer = JsonlWriter(Path(d) / "ev.jsonl")
        run(streamed, writer.write)
        writer.close()
        got = (Path(d) / "ev.jsonl").read_text(encoding="utf-8").splitlines()
    assert sorted(got) == sorted(e.to_json() for e in kept.all_events())
    assert streamed.sessions == kept.sessions == len(actions) + 2
    # The ended sessions are not kept in memory once streamed: only the current one.
    assert streamed.board_events == []
    assert len(streamed.all_events()) == len(streamed.sim.events)


def test_a_full_disk_stops_the_file_not_the_serve(elf, capsys):
    """/dev/full refuses every write (ENOSPC): one error line, the serve runs to its
    duration, exit 2."""
    nano = EmulatedNano(_board(), elf, Scenario(60.0, 25.0, CONTACT_DELAY_S))
    nano.place()  # events from the first slice on
    code = serve(nano, PtyPort(), fast=True, duration_s=0.05, events_path="/dev/full",
                 out=io.StringIO())
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and nano.t_s == 0.05
    assert [e for e in err if "error" in e] == [err[0]]
    assert err[0].startswith("reflexsim: error: --events /dev/full: No space left on device")
    assert nano.take_events() == []  # no longer collected once the file is given up
