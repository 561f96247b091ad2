"""Hostile inputs to the bench scripts (issue 14, round 3 audit): every option is checked by
its type (a number in its unit and range, one line, exit 2) and the port is opened before
the CSV, so a wrong ``--port`` neither writes nor truncates a previous ``--out``.

Before: ``--timeout nan`` was accepted (a NaN deadline never passes, so a wait for a lost
event never ended), ``threshold_sweep --thresholds nan`` was a ValueError traceback from
``round``, argparse errors printed the whole usage block, and a missing, busy or non-tty
port left an empty CSV over the previous one and exited 1 like a lost device.

The scripts run in this process (``main(argv)``), except one case that checks the real
entry point's exit status.
"""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.device import Device

from .conftest import BENCH

SCRIPTS = ("measure_release", "host_brain", "threshold_sweep")


def _script(name: str):
    if str(BENCH) not in sys.path:
        sys.path.insert(0, str(BENCH))
    return importlib.import_module(name)


def _run(capsys, name: str, *argv: str) -> tuple[int, str]:
    try:
        rc = _script(name).main([*argv, "--no-progress", "--no-plot"])
    except SystemExit as exc:  # argparse
        rc = exc.code
    return rc, capsys.readouterr().err


#: (script, option, bad values): the option's unit and range are in the message.
BAD_OPTIONS = [
    (s, "--timeout", ["nan", "inf", "-1", "0", "1e308", "", "x"]) for s in SCRIPTS] + [
    (s, "--boot-timeout", ["nan", "-inf", "-5", "0"]) for s in SCRIPTS] + [
    ("measure_release", "--trials", ["0", "-1", "1.5", "nan", "1e400"]),
    ("measure_release", "--ready-temp", ["nan", "-41", "151", "inf"]),
    ("measure_release", "--ready-margin", ["0", "-1", "nan", "1e9"]),
    ("measure_release", "--ready-timeout", ["0", "nan", "inf"]),
    ("host_brain", "--hz", ["0", "1001", "nan", "2.5"]),
    ("host_brain", "--threshold-c", ["nan", "inf", "-300", "1e308"]),
    ("threshold_sweep", "--thresholds", ["nan", "1e308", "-inf", "200"]),
    ("threshold_sweep", "--hz", ["0", "5000"]),
]


@pytest.mark.parametrize("script,option,values", BAD_OPTIONS,
                         ids=[f"{s}{o}" for s, o, _ in BAD_OPTIONS])
def test_bad_numbers_are_one_line_naming_option_and_range(capsys, tmp_path, script, option,
                                                          values):
    out = tmp_path / "r.csv"
    for v in values:
        rc, err = _run(capsys, script, "--port", "/nonexistent", "--out", str(out),
                       f"{option}={v}")
        lines = err.strip().splitlines()
        assert rc == 2 and len(lines) == 1 and option in err and "allowed" in err, (v, err)
        assert not out.exists()


@pytest.mark.parametrize("script", SCRIPTS)
@pytest.mark.parametrize("port", ["/nonexistent-port", "{file}", "{dir}", "/dev/null", "",
                                  "socket://127.0.0.1:1", "socket://no-such-host.invalid:1",
                                  "foo://bar"])
def test_a_port_that_cannot_be_opened_keeps_the_previous_csv(capsys, tmp_path, script, port):
    (tmp_path / "regular").write_text("not a tty")
    port = port.format(file=tmp_path / "regular", dir=tmp_path)
    out = tmp_path / "previous.csv"
    out.write_text("trial,release_s\n1,0.02\n")
    rc, err = _run(capsys, script, "--port", port, "--out", str(out), "--boot-timeout", "0.5")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--port" in err, err
    assert out.read_text() == "trial,release_s\n1,0.02\n"  # untouched


def test_a_busy_port_is_one_line_and_the_holder_unharmed(capsys, tmp_path, served_pty):
    out = tmp_path / "r.csv"
    with Device.open(served_pty.url) as dev:
        rc, err = _run(capsys, "measure_release", "--port", served_pty.url, "--out", str(out))
        assert rc == 2 and "in use" in err and len(err.strip().splitlines()) == 1, err
        assert dev.command("PING").command == "PING"
    assert not out.exists()


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(st.sampled_from(["--timeout", "--boot-timeout", "--trials", "--hz", "--thresholds",
                        "--ready-temp", "--threshold-c"]),
       st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                 st.integers(-10**30, 10**30).map(str), st.text(max_size=8)),
       st.sampled_from(SCRIPTS))
def test_any_option_value_is_taken_or_refused_in_one_line(tmp_path_factory, option, value,
                                                         script):
    """Any value: refused in one line (exit 2), or taken and then the missing port refused
    in one line (exit 2); never a traceback, never the usage block."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("o") / "r.csv"
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = _script(script).main(["--port", "/nonexistent", "--out", str(out),
                                       f"{option}={value}", "--no-progress", "--no-plot"])
        except SystemExit as exc:
            rc = exc.code
    assert rc == 2 and len(err.getvalue().strip().splitlines()) == 1, (value, err.getvalue())
    assert not out.exists()


def test_real_entry_point_exit_status(tmp_path):
    p = subprocess.run([sys.executable, str(BENCH / "threshold_sweep.py"), "--port", "x",
                        "--thresholds", "nan"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "--thresholds" in p.stderr
