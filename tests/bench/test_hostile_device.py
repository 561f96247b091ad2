"""The bench scripts against a device that misbehaves (tests/bench/fakenano.py, a real pty):
noise on the line, a line of a megabyte and events with nonsense fields are recorded as
warnings and the run goes on; half a line and then silence, silence, and a pulled cable end
the run with one error line, exit 1, every finished trial kept in the CSV; a run killed
outright (SIGKILL, no clean-up) loses no finished row.

Each run is bounded: the scripts' ``--timeout``/``--boot-timeout`` are short here and the
in-process run has a hard cap (:data:`RUN_CAP_S`), past which the test fails as a hang.

Before: one malformed line anywhere in a run (noise, a megabyte line, a bad field) stopped
``measure_release.py`` with exit 1 after the trial it fell in.
"""

from __future__ import annotations

import csv
import importlib
import signal
import subprocess
import sys
import threading
import time

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from .conftest import BENCH, REPO
from .fakenano import FakeNano

#: Trials asked for; the device misbehaves from the third GRIP on.
TRIALS, BAD_FROM = 5, 3
#: The scripts' waits here (s): a trial's events come within 0.1 ms of each other.
STEP_TIMEOUT_S = 1.0
#: Hard cap on one in-process run (s): boot, five trials, and at most two step timeouts.
RUN_CAP_S = 30.0


def _script(name: str):
    if str(BENCH) not in sys.path:
        sys.path.insert(0, str(BENCH))
    return importlib.import_module(name)


def _rows(path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _run_capped(capsys, dev: FakeNano, script: str, argv: list[str]) -> tuple[int, str]:
    """Run bench script ``script`` with ``argv`` against ``dev`` in a thread, failing past
    :data:`RUN_CAP_S`: its exit code and standard error."""
    result: dict = {}

    def go():
        try:
            result["rc"] = _script(script).main(argv)
        except BaseException as exc:  # noqa: BLE001 - reported by the test below
            result["exc"] = exc

    t = threading.Thread(target=go, daemon=True)
    t.start()
    t.join(RUN_CAP_S)
    dev.close()
    assert not t.is_alive(), f"{script} hung against a {dev.how!r} device"
    assert "exc" not in result, repr(result.get("exc"))
    return result["rc"], capsys.readouterr().err


def _measure(capsys, dev: FakeNano, out, *extra: str) -> tuple[int, str]:
    """measure_release.py against ``dev``."""
    return _run_capped(capsys, dev, "measure_release", [
        "--port", dev.url, "--trials", str(TRIALS), "--out", str(out), "--no-plot",
        "--no-progress", "--timeout", str(STEP_TIMEOUT_S), "--boot-timeout", "5",
        "--ready-timeout", str(STEP_TIMEOUT_S), "--summary", str(out.with_suffix(".json")),
        *extra])


def _sweep(capsys, dev: FakeNano, out) -> tuple[int, str]:
    """threshold_sweep.py against ``dev``: one threshold, :data:`TRIALS` grips."""
    return _run_capped(capsys, dev, "threshold_sweep", [
        "--port", dev.url, "--thresholds", "40", "--trials", str(TRIALS), "--out", str(out),
        "--no-plot", "--no-progress", "--timeout", str(STEP_TIMEOUT_S)])


@pytest.mark.parametrize("how", ["noise", "megaline", "bad_fields"])
def test_threshold_sweep_takes_garbled_lines_as_warnings(capsys, tmp_path, how):
    dev = FakeNano(how, bad_from=BAD_FROM, seed=2)
    out = tmp_path / "sweep.csv"
    rc, err = _sweep(capsys, dev, out)
    assert rc == 0, err
    rows = _rows(out)
    assert [int(r["trial"]) for r in rows] == list(range(1, TRIALS + 1))
    assert all(r["detect_s"] and r["reflex_s"] for r in rows), rows
    # The reflex's temperature comes from the telemetry line before its event (39.90 °C).
    assert {float(r["reflex_temp_c"]) for r in rows} == {39.9}
    assert any(ln.startswith("warning: malformed line") for ln in err.splitlines()), err


def _complete(row: dict) -> bool:
    return all(row[k] != "" for k in ("reflex_s", "detect_s", "open_s", "release_s", "rearm_s"))


@pytest.mark.parametrize("how", ["noise", "megaline", "bad_fields"])
def test_garbled_lines_are_warnings_and_the_run_goes_on(capsys, tmp_path, how):
    dev = FakeNano(how, bad_from=BAD_FROM, seed=1)
    out = tmp_path / "release.csv"
    rc, err = _measure(capsys, dev, out)
    assert rc == 0, err
    rows = _rows(out)
    assert [int(r["trial"]) for r in rows] == list(range(1, TRIALS + 1))
    # The garbage came before the trial's detect: every trial kept all its events.
    assert all(_complete(r) for r in rows), rows
    assert float(rows[0]["reflex_s"]) == pytest.approx(0.010, abs=1e-6)  # micros, exact
    warnings = [ln for ln in err.splitlines() if ln.startswith("warning: malformed line")]
    assert warnings and all(ln.endswith("(ignored)") for ln in warnings), err
    import json

    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["malformed_lines"] >= (TRIALS - BAD_FROM + 1)
    assert "Traceback" not in err


@settings(max_examples=15, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=st.binary(max_size=200))
@example(junk=b"EV 1 grip*00")                        # a wrong checksum on a real kind
@example(junk=b"OK STATUS t=5 hot=1*" + b"\x00" * 3)  # a reply nobody asked for, broken
@example(junk=b"\n" * 50 + b"\r" * 50)                # empty lines, bare CRs
@example(junk=b"T 1 2 3 4 5 6")                       # telemetry without a checksum
def test_any_bytes_mid_trial_are_warnings_and_the_run_goes_on(capsys, tmp_path_factory, junk):
    """Any bytes (then a line end) before each bad trial's detect: exit 0 with every trial,
    warned for what did not parse; never a hang or a traceback. A line that is a valid
    event is taken as one (it may end the trial early), never an error."""
    dev = FakeNano("inject", bad_from=BAD_FROM, inject=junk)
    out = tmp_path_factory.mktemp("inject") / "release.csv"
    rc, err = _measure(capsys, dev, out)
    assert rc == 0, err
    assert "Traceback" not in err and not [ln for ln in err.splitlines()
                                           if ln.startswith("error:")]
    rows = _rows(out)
    assert [int(r["trial"]) for r in rows] == list(range(1, TRIALS + 1))
    assert all(_complete(r) for r in rows[:BAD_FROM - 1])


@pytest.mark.parametrize("how,message", [
    ("partial_then_silent", "no reply to STATUS"),
    ("silent", "no reply to STATUS"),
    ("disconnect", "went away"),
])
def test_a_device_that_stops_is_one_error_line_and_finished_rows_are_kept(capsys, tmp_path,
                                                                            how, message):
    dev = FakeNano(how, bad_from=BAD_FROM)
    out = tmp_path / "release.csv"
    t0 = time.monotonic()
    rc, err = _measure(capsys, dev, out)
    assert rc == 1, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and message in errors[0], err
    assert "Traceback" not in err
    rows = _rows(out)
    # The trials before the misbehaviour are complete; the one it hit is kept as far as it
    # got (its grip and reflex), written when its wait for more events ran out.
    done = [r for r in rows if _complete(r)]
    assert [int(r["trial"]) for r in done] == list(range(1, BAD_FROM))
    assert f"{len(rows)} rows kept" in errors[0]
    # Bounded: a step timeout for the trial's events, one for the next STATUS (1 s each).
    assert time.monotonic() - t0 < 3 * STEP_TIMEOUT_S + 10


def test_a_run_killed_outright_keeps_every_finished_row(tmp_path):
    """SIGKILL (no handler runs, nothing is flushed at exit): every row written so far is
    on disk, whole, because each is flushed as it is written."""
    dev = FakeNano("good")
    out = tmp_path / "release.csv"
    proc = subprocess.Popen([sys.executable, str(BENCH / "measure_release.py"), "--port",
                             dev.url, "--trials", "100000", "--out", str(out), "--no-plot",
                             "--no-progress", "--timeout", "5"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # Wait on the script's own report of finished trials (one stdout line each).
        for _ in range(3):
            line = proc.stdout.readline()
            assert line.startswith("trial "), (line, proc.stderr.read() if not line else "")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
        proc.stdout.close()
        proc.stderr.close()
        dev.close()
    text = out.read_text()
    assert text.endswith("\n")  # no half-written row
    rows = _rows(out)
    assert len(rows) >= 3
    assert [int(r["trial"]) for r in rows] == list(range(1, len(rows) + 1))
    assert all(_complete(r) for r in rows)


@pytest.mark.parametrize("flag", ["--out", "--summary", "--plot"])
@pytest.mark.parametrize("kind,words", [("fifo", "not a regular file"),
                                        ("folder", "is a directory"),
                                        ("below_a_file", "is a file, not a directory"),
                                        ("under_proc", "cannot write")])
def test_an_output_that_cannot_be_a_file_is_refused_before_the_device(capsys, tmp_path, flag,
                                                                      kind, words):
    """Before (below a file): "cannot create its folder: File exists"."""
    import os

    (tmp_path / "afile").write_text("x")
    os.mkfifo(tmp_path / "fifo")
    bad = {"fifo": tmp_path / "fifo", "folder": tmp_path,
           "below_a_file": tmp_path / "afile" / "x.csv", "under_proc": "/proc/x.csv"}[kind]
    dev = FakeNano("good")
    outputs = {"--out": str(tmp_path / "r.csv"), flag: str(bad)}
    try:
        rc = _script("measure_release").main(
            ["--port", dev.url, "--no-progress", *(x for kv in outputs.items() for x in kv)])
    finally:
        dev.close()
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and flag in err and words in err, err
    assert dev.grips == 0 and not (tmp_path / "r.csv").exists()
