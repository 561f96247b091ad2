"""Fixtures for the serial-protocol and bench tests: `reflexsim serve` as a real process."""

from __future__ import annotations

import signal
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from reflexsim.mcu.build import BuildResult, build_firmware

from ..childproc import serve_argv, spawn, stop

REPO = Path(__file__).resolve().parents[2]
BENCH = REPO / "bench"
#: Short trials: the bead cools in 0.3 s in air instead of 15 s (Vishay's figure), and
#: thermal contact starts 50 ms after GRIP.
SERVE_ARGS = ["--fast", "--set", "thermal.tau_air_s=0.3", "--contact-delay", "0.05"]
#: Longest a test waits for the emulator to come up or go down (s): building the firmware
#: and the simavr shim on a clean cache takes ~15 s on 2 cores.
START_TIMEOUT_S = 120.0


@dataclass
class Served:
    """A running `reflexsim serve` and the URL it printed first."""

    proc: subprocess.Popen
    url: str

    def control(self, line: str) -> str:
        """Send one control line on stdin and return its reply line."""
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return self.proc.stdout.readline().strip()

    def stop(self, sig: int = signal.SIGTERM) -> int:
        """Send ``sig`` and wait for the exit (SIGKILL after :data:`START_TIMEOUT_S`)."""
        return stop(self.proc, sig, START_TIMEOUT_S)


def start_serve(*transport: str, extra: tuple[str, ...] = ()) -> Served:
    """A ``reflexsim serve`` child that dies with this process (:mod:`tests.childproc`)."""
    proc = spawn(serve_argv(*transport, *SERVE_ARGS, *extra), stdin=subprocess.PIPE,
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        url = proc.stdout.readline().strip()  # blocks until the emulator prints its port
        if not url:
            err = proc.stderr.read()
            raise AssertionError(f"reflexsim serve printed no URL: {err}")
    except BaseException:
        stop(proc, signal.SIGKILL)
        raise
    return Served(proc, url)


@pytest.fixture(scope="session")
def firmware() -> BuildResult:
    """The sketch (default config), built once (content-hashed cache)."""
    return build_firmware()


@pytest.fixture(scope="module")
def served_pty(firmware) -> Iterator[Served]:
    s = start_serve("--pty")
    yield s
    s.stop()


@pytest.fixture(scope="module")
def served_tcp(firmware) -> Iterator[Served]:
    s = start_serve("--tcp", "0")
    yield s
    s.stop()
