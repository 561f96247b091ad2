"""Each bench script end to end against `reflexsim serve`, as a lab would run it."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys

import pytest

from reflexsim.device import Device
from reflexsim.mcu.fwconfig import comparator_trip_temperature_c
from reflexsim.params import BoardParams
from reflexsim.race import run_race

from .conftest import BENCH, REPO, START_TIMEOUT_S, start_serve

#: Bytes of a telemetry line ("T 123 4567890 670 0 4001 2*HH\r\n") and of "OPEN*HH\r\n":
#: the host cannot act before the first has crossed the link and the second come back.
T_LINE_MIN_BYTES, OPEN_LINE_BYTES = 26, 9
#: 8N1 at 115200 Bd: 10 bit-times per byte.
BYTE_S = 10 / 115200
#: The firmware compares its 4-sample average against the threshold in 0.01 degC steps.
DETECT_ATOL_C = 0.01
#: What the firmware reads at the last telemetry sample before Q rises, below the
#: comparator's trip temperature: samples 5 ms apart at 200 Hz while the bead heats at
#: ~20 K/s (0.1 K), the 4-sample average's lag (0.03 K) and one ADC code (0.12 K).
REFLEX_READ_ATOL_C = 0.3


#: The reflex run's travel from the override to the release on defaults (s).
_RACE = run_race(BoardParams(), record=False).reflex
REFLEX_MOTION_S = _RACE.release_s - _RACE.override_s
#: The sketch polls its release sensor once per pass of loop(), which an analogRead (104 µs)
#: can hold up; Q-sense is stamped in its interrupt: 0.3 ms covers both with margin.
RELEASE_POLL_ATOL_S = 3e-4


def _run(script: str, *args: str, timeout: float = START_TIMEOUT_S) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCH / script), *args, "--no-progress"],
                          capture_output=True, text=True, timeout=timeout, cwd=REPO)


def _rows(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_measure_release(served_pty, tmp_path):
    out = tmp_path / "release.csv"
    r = _run("measure_release.py", "--port", served_pty.url, "--trials", "2", "--out",
             str(out), "--summary", str(tmp_path / "s.json"), "--timeout", "20")
    assert r.returncode == 0, r.stderr
    rows = _rows(out)
    assert [int(x["trial"]) for x in rows] == [1, 2]
    for row in rows:
        reflex, opened = float(row["reflex_s"]), float(row["open_s"])
        # The analog path beats the firmware: it trips at 39.6 degC, the firmware at 40.
        assert row["drive_path"] == "reflex" and 0 < reflex < opened
        assert float(row["drive_s"]) == reflex
        # The release sensor's event: the fingers' travel after the override takes the
        # bridge, as the behavioural race has it, give or take the sketch's polling.
        motion = float(row["release_s"]) - reflex
        assert motion == pytest.approx(REFLEX_MOTION_S, abs=RELEASE_POLL_ATOL_S)
        # Every trial starts with the bead back near ambient (25 degC, the default margin 1 K).
        assert abs(float(row["start_temp_c"]) - BoardParams().scenario.ambient_c) < 1.0 + 0.2
        assert float(row["detect_temp_c"]) >= BoardParams().brain.threshold_c - DETECT_ATOL_C
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["n_rows"] == 2 and summary["brain_lag_s"]["median"] > 0
    assert (tmp_path / "release.png").stat().st_size > 0
    assert "median" in r.stdout


def test_threshold_sweep(served_pty, tmp_path):
    out = tmp_path / "sweep.csv"
    r = _run("threshold_sweep.py", "--port", served_pty.url, "--thresholds", "38", "42",
             "--trials", "1", "--out", str(out), "--timeout", "20")
    assert r.returncode == 0, r.stderr
    rows = _rows(out)
    assert [float(x["threshold_c"]) for x in rows] == [38.0, 42.0]
    # Below the comparator's trip (39.6 degC) the brain is first; above it the reflex
    # releases the object and the bead cools before the brain's threshold is reached.
    # (a flake seen once in CI under load: the 42 degC row had neither path; rows and the
    # script's warnings are printed to tell why the next time)
    assert [x["first_path"] for x in rows] == ["brain", "reflex"], (rows, r.stderr[-2000:])
    assert float(rows[0]["detect_temp_c"]) >= 38.0 - DETECT_ATOL_C
    assert rows[1]["detect_temp_c"] == ""
    trip_c = comparator_trip_temperature_c(BoardParams())
    assert trip_c - REFLEX_READ_ATOL_C <= float(rows[1]["reflex_temp_c"]) <= trip_c


def test_host_brain(served_tcp, tmp_path):
    out = tmp_path / "host.csv"
    r = _run("host_brain.py", "--port", served_tcp.url, "--trials", "2", "--hz", "200",
             "--threshold-c", "38", "--out", str(out), "--timeout", "20")
    assert r.returncode == 0, r.stderr
    rows = _rows(out)
    assert len(rows) == 2
    floor = (T_LINE_MIN_BYTES + OPEN_LINE_BYTES) * BYTE_S
    for row in rows:
        assert float(row["cross_temp_c"]) >= 38.0 - DETECT_ATOL_C
        assert float(row["host_latency_s"]) > floor
    # Settings restored: the firmware releases by itself again, telemetry is off.
    with Device.open(served_tcp.url) as dev:
        assert dev.get("auto") == 1 and dev.get("stream_hz") == 0


def _start_script(url: str, out) -> subprocess.Popen:
    # More trials than any run could finish before the test interrupts it after the first
    # (with 50, a loaded machine let the script finish them all first: exit 0, not 130).
    return subprocess.Popen([sys.executable, str(BENCH / "measure_release.py"), "--port", url,
                             "--trials", "1000000", "--out", str(out), "--no-progress",
                             "--no-plot", "--timeout", "20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)


def _wait_first_trial(proc: subprocess.Popen) -> None:
    for line in proc.stdout:  # blocks on the script's output
        if line.startswith("trial 1:"):
            return
    pytest.fail(f"no trial finished: {proc.stderr.read()}")


@pytest.mark.parametrize("how", ["ctrl_c", "port_vanishes"])
def test_interrupt_keeps_data(firmware, tmp_path, how):
    served = start_serve("--pty")
    out = tmp_path / "release.csv"
    proc = _start_script(served.url, out)
    try:
        _wait_first_trial(proc)
        if how == "ctrl_c":
            proc.send_signal(signal.SIGINT)
        else:
            served.stop(signal.SIGKILL)  # the USB cable pulled out
        rest, err = proc.communicate(timeout=START_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
        served.stop()
    rows = _rows(out)
    assert len(rows) >= 1 and rows[0]["trial"] == "1"
    if how == "ctrl_c":
        assert proc.returncode == 130 and "interrupted" in err
    else:
        assert proc.returncode == 1 and "went away" in err, err
    assert f"({len(rows)} rows)" in rest
