"""No orphaned ``reflexsim serve``: one spawned by the tests' helper dies with the process
that spawned it (SIGKILL included); ``--quit-on-eof`` ends one whose control pipe closes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from reflexsim.device import Device

from ..childproc import is_gone, serve_argv, spawn, stop, wait_gone

TESTS = Path(__file__).resolve().parents[1]
#: Longest wait (s) for the serve to come up (a firmware build on a clean cache, 2 busy
#: cores) and to be gone once its parent is: a SIGKILL is delivered at the parent's exit.
DEADLINE_S = 180.0
GONE_S = 30.0
#: One reply over the pty (s): a few ms of device time, plus scheduling on a busy machine.
READ_TIMEOUT_S = 10.0

#: The intermediate process: spawns a serve (through the helper, or plainly as the tests
#: did before), prints its pid once the serve printed its port, then waits to be killed.
INTERMEDIATE = """
import subprocess, sys
sys.path.insert(0, sys.argv[1])
from childproc import serve_argv, spawn
argv = serve_argv("--pty", "--fast", "--no-control")
popen = spawn if sys.argv[2] == "helper" else subprocess.Popen
p = popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
url = p.stdout.readline().strip()
print(p.pid, url, flush=True)
sys.stdin.read()
"""


@pytest.mark.parametrize("how", ["helper", "plain_popen"])
def test_serve_dies_with_the_process_that_spawned_it(how):
    """Before (``plain_popen``, how the tests spawned it): the serve outlives its killed
    parent and runs on; through the helper it is gone."""
    mid = subprocess.Popen([sys.executable, "-c", INTERMEDIATE, str(TESTS), how],
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    pid = pidfd = None
    try:
        pid_text, url = mid.stdout.readline().split()
        pid = int(pid_text)
        assert url.startswith("/dev/pts/")
        pidfd = os.pidfd_open(pid)
        mid.kill()  # SIGKILL: no handler, no teardown runs in it
        assert mid.wait(timeout=DEADLINE_S) == -signal.SIGKILL
        if how == "helper":
            assert wait_gone(pidfd, GONE_S), f"serve {pid} outlived its parent"
        else:
            assert not is_gone(pid)  # the orphan the helper exists for
    finally:
        if pidfd is not None:
            os.close(pidfd)
        if pid is not None and not is_gone(pid):
            os.kill(pid, signal.SIGKILL)
        stop(mid, signal.SIGKILL)


def test_quit_on_eof_ends_the_serve_when_its_control_pipe_closes(tmp_path):
    """Its controller gone (the pipe's write end closed), the serve stops cleanly: exit 0,
    its events file complete."""
    events = tmp_path / "ev.jsonl"
    proc = spawn(serve_argv("--pty", "--fast", "--quit-on-eof", "--events", str(events)),
                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                 text=True)
    try:
        assert proc.stdout.readline().startswith("/dev/pts/"), proc.stderr.read()
        proc.stdin.write("status\n")
        proc.stdin.flush()
        assert proc.stdout.readline().startswith("status t_s=")
        proc.stdin.close()
        assert proc.wait(timeout=DEADLINE_S) == 0
        err = proc.stderr.read()
        assert "stopped at t_s=" in err and f"wrote {events}" in err
        assert events.read_text(encoding="utf-8").endswith("\n")
    finally:
        stop(proc, signal.SIGKILL)


def test_without_quit_on_eof_a_closed_control_pipe_leaves_it_running():
    """The default (as before): a ``status`` piped in is not a request to stop."""
    proc = spawn(serve_argv("--pty", "--fast"), stdin=subprocess.PIPE,
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("/dev/pts/"), proc.stderr.read()
        proc.stdin.write("status\n")
        proc.stdin.close()
        assert proc.stdout.readline().startswith("status t_s=")
        # Written after the EOF, answered in a later slice: the serve saw the EOF and goes on.
        with Device.open(url) as dev:
            assert dev.command("PING", timeout_s=READ_TIMEOUT_S).command == "PING"
        assert proc.poll() is None
        assert stop(proc, signal.SIGTERM) == 0
    finally:
        stop(proc, signal.SIGKILL)
