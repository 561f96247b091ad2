"""Child processes that die with the test run: the one way tests spawn ``reflexsim serve``.

A ``reflexsim serve`` runs until it is signalled; one left behind by a killed pytest kept a
core busy for 45 minutes. :func:`spawn` starts a child in its own process group with Linux's
``PR_SET_PDEATHSIG`` set to SIGKILL, so the kernel kills it when the thread that spawned it
ends (pytest killed by SIGKILL or SIGTERM included); :func:`stop` ends it (and anything it
started in its group) in a fixture's teardown.
"""

from __future__ import annotations

import ctypes
import os
import select
import signal
import subprocess
import sys
from collections.abc import Sequence

__all__ = ["spawn", "stop", "serve_argv", "wait_gone", "is_gone", "STOP_TIMEOUT_S"]

#: ``prctl`` option of <linux/prctl.h>: the signal a process gets when its parent dies.
PR_SET_PDEATHSIG = 1
#: How long (s) :func:`stop` waits for a clean exit after its signal before SIGKILL: a serve
#: ends within one 2 ms slice plus a flush; a loaded 2-core machine may take seconds.
STOP_TIMEOUT_S = 30.0


def _die_with_parent(parent_pid: int) -> None:
    """In the child, between fork and exec: SIGKILL when the parent goes (survives exec)."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        os._exit(127)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(127)


def serve_argv(*args: str) -> list[str]:
    """``python -m reflexsim.cli serve ARGS`` with this interpreter."""
    return [sys.executable, "-m", "reflexsim.cli", "serve", *args]


def spawn(argv: Sequence[str], **popen_kw) -> subprocess.Popen:
    """:class:`subprocess.Popen` of ``argv`` that dies with this process (Linux only).

    The child gets a process group of its own (``stop`` ends it and its own children, a
    Ctrl-C in the terminal goes to pytest, whose teardown stops it) and SIGKILL when the
    spawning thread ends.
    """
    parent = os.getpid()
    return subprocess.Popen(list(argv), process_group=0,
                            preexec_fn=lambda: _die_with_parent(parent), **popen_kw)


def stop(proc: subprocess.Popen, sig: int = signal.SIGTERM,
         timeout_s: float = STOP_TIMEOUT_S) -> int:
    """Send ``sig``, wait up to ``timeout_s`` for the exit, then SIGKILL the child's process
    group; close its pipes. Returns the exit code (negative: the signal that ended it)."""
    try:
        if proc.poll() is None:
            proc.send_signal(sig)
        try:
            return proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            _kill_group(proc.pid)
            return proc.wait(timeout=timeout_s)
    finally:
        _kill_group(proc.pid)  # what it started in its group, if anything is left
        for f in (proc.stdin, proc.stdout, proc.stderr):
            if f is not None:
                f.close()


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def is_gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (no such process, or a zombie nobody reaped yet)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            stat = f.read()
    except (FileNotFoundError, ProcessLookupError):
        return True
    return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")


def wait_gone(pidfd: int, timeout_s: float) -> bool:
    """Wait (no polling loop) until the process of ``pidfd`` (:func:`os.pidfd_open`) ends;
    True if it did within ``timeout_s``."""
    ready, _, _ = select.select([pidfd], [], [], timeout_s)
    return bool(ready)
