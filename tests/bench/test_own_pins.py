"""`reflexsim serve --sketch DIR` with the pins moved by the [mcu] table: the emulated board
wires whatever pins the parameters declare, and the bench scripts still work."""

from __future__ import annotations

import csv
import subprocess
import sys

from .conftest import BENCH, REPO, START_TIMEOUT_S, start_serve

#: The project's sketch on other pins: IN1 on D4, the 555 RESET on D8, Q sensed on D3 (INT1;
#: the sketch attaches its interrupt to whatever pin it is given), the release sensor on D11.
#: IN2 stays a Timer0 PWM pin.
MOVED = ("--set", "mcu.cmd1_pin=D4", "--set", "mcu.reset_n_pin=D8", "--set",
         "mcu.q_sense_pin=D3", "--set", "mcu.release_sense_pin=D11")


def test_serve_own_sketch_folder_on_moved_pins(tmp_path):
    served = start_serve("--tcp", "0", extra=("--sketch", str(REPO / "firmware" /
                                                              "reflex_gripper"), *MOVED))
    try:
        out = tmp_path / "release.csv"
        r = subprocess.run([sys.executable, str(BENCH / "measure_release.py"), "--port",
                            served.url, "--trials", "1", "--out", str(out), "--timeout", "20",
                            "--quiet"], capture_output=True, text=True,
                           timeout=START_TIMEOUT_S, cwd=REPO)
        assert r.returncode == 0, r.stderr
        with open(out, newline="") as f:
            (row,) = list(csv.DictReader(f))
    finally:
        served.stop()
    # The firmware sensed Q on D3 (reflex_s), decided and commanded over D4/D6 (open_s), and
    # its RESET on D8 reached the 555 (rearm_s, the board's monostable.reset_release).
    assert row["drive_path"] == "reflex"
    reflex, opened, rearm = float(row["reflex_s"]), float(row["open_s"]), float(row["rearm_s"])
    assert reflex < opened < rearm
