"""Hostile command lines: every bad number, path and file gets one clear line and exit 2,
before any work; the cases of issue 14 as a table, and hypothesis over each class."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .tally import run_cli

#: Numbers that are never valid for a bounded option (and their spellings).
NON_NUMBERS = ["nan", "NaN", "inf", "-inf", "", "abc", "1e", "0x10", "--", "1,5", "1_0_",
               "9" * 400, "-" + "9" * 400, "1e400", "\x00", "é"]

#: (command prefix, option, a value below the range, a value above it) for bounded options.
#: The prefixes keep a wrongly accepted run short (a silent accept must not run for minutes).
BOUNDED = [
    (["race"], "--object-temp", "-274", "501"),
    (["race"], "--ambient", "-300", "1e6"),
    (["race"], "--contact", "-1", "1e8"),
    (["race"], "--duration", "0", "1e8"),
    (["tune", "--no-sim"], "--trip-temp", "-300", "1e6"),
    (["tune", "--no-sim"], "--pot-ratio", "0", "1"),
    (["montecarlo", "--n", "8"], "--seed", "-1", str(2**64)),
    (["montecarlo", "--n", "8"], "--jobs", "-1", "5000"),
    (["montecarlo"], "--n", "0", "1e14"),
    (["learn", "--configs", "1", "--no-progress"], "--seed", "-1", str(2**64)),
    (["learn", "--no-progress"], "--configs", "0", "x"),
    (["serve", "--pty", "--no-control", "--fast", "--duration", "0.01"], "--object-temp",
     "-274", "1e6"),
    (["serve", "--pty", "--no-control", "--fast", "--duration", "0.01"], "--ambient",
     "-300", "600"),
    (["serve", "--pty", "--no-control", "--fast", "--duration", "0.01"], "--contact-delay",
     "-1", "2e7"),
    (["serve", "--pty", "--no-control", "--fast"], "--duration", "-1", "1e8"),
    (["serve", "--pty", "--no-control", "--fast", "--duration", "0.01"], "--speed", "0",
     "1e7"),
    (["serve", "--no-control", "--fast", "--duration", "0.01"], "--tcp", "-1", "99999"),
]
IDS = [f"{p[0]}{o}" for p, o, _, _ in BOUNDED]


@pytest.mark.parametrize("prefix,option,below,above", BOUNDED, ids=IDS)
def test_out_of_range_and_non_numbers_refused(prefix, option, below, above):
    for value in [below, above, *NON_NUMBERS]:
        o = run_cli([*prefix, f"{option}={value}"], bad=True)
        assert o.kind == "clear_error", (option, value, o)
        assert option in o.stderr or "scenario." in o.stderr or "trip" in o.stderr, o.stderr


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(i=st.integers(0, len(BOUNDED) - 1),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                       st.integers().map(str), st.text(max_size=12)))
def test_any_value_is_accepted_or_refused_clearly(i, value):
    """Hypothesis over every bounded option: a valid value runs, anything else is one line."""
    prefix, option, _, _ = BOUNDED[i]
    if prefix[0] in ("serve", "learn") or option == "--n":
        return  # accepted values would start the emulator or long work; covered above
    o = run_cli([*prefix, f"{option}={value}"], bad=False)
    assert o.kind in ("clear_error", "accepted_valid"), (option, value, o)


# ------------------------------------------------------------------ files and outputs
@pytest.fixture(scope="module")
def hostile_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    fifo = d / "fifo.toml"
    os.mkfifo(fifo)
    (d / "latin1.toml").write_bytes(b"[scenario]\nambient_c = 25.0 # \xe9\n")
    (d / "binary.toml").write_bytes(bytes(range(256)))
    (d / "huge_int.toml").write_text("[thermistor]\nr25_ohm = " + "9" * 400 + "\n")
    (d / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    (d / "wrong_type.toml").write_text("[comparator]\npot_ratio = \"high\"\n")
    (d / "nan.toml").write_text("[scenario]\nobject_temp_c = nan\n")
    (d / "fall_above_rise.toml").write_text("[brain]\ninput_fall_v = 2.9\n")
    (d / "slow_loop.toml").write_text("[brain]\nconversion_s = 0.002\n")
    (d / "open_65536.toml").write_text("[brain]\nopen_time_s = 65.536\n")
    (d / "table.toml").write_text("scenario = 5\n")
    (d / "subdir").mkdir()
    return d


FILES = ["fifo.toml", "latin1.toml", "binary.toml", "huge_int.toml", "deep.toml",
         "wrong_type.toml", "nan.toml", "fall_above_rise.toml", "slow_loop.toml",
         "open_65536.toml", "table.toml", "subdir", "missing.toml"]
FILE_COMMANDS = [["race", "--params"], ["tune", "--no-sim", "--trip-temp", "45", "--params"],
                 ["montecarlo", "--n", "8", "--params"], ["montecarlo", "--n", "8", "--spec"],
                 ["firmware", "config", "--params"], ["crosscheck", "--params"],
                 ["sweep", "comparator.pot_ratio=0.6:0.7:2", "--params"],
                 ["serve", "--pty", "--no-control", "--duration", "0.01", "--params"]]


@pytest.mark.parametrize("name", FILES)
@pytest.mark.parametrize("cmd", FILE_COMMANDS, ids=lambda c: "-".join(c[:1] + c[-1:]))
def test_hostile_parameter_files(hostile_files, cmd, name):
    if cmd[-1] == "--spec" and name in ("fall_above_rise.toml", "slow_loop.toml",
                                         "open_65536.toml", "table.toml", "nan.toml"):
        return  # board tables are unknown keys to a spec: covered by the spec's own tests
    o = run_cli([*cmd, str(hostile_files / name)], bad=True)
    assert o.kind == "clear_error", o


OUTPUTS = [
    ["race", "--plot", "{bad}"], ["race", "--trace", "{bad}"], ["race", "--events", "{bad}"],
    ["race", "--engine", "cosim", "--vcd", "{bad}"],
    ["montecarlo", "--n", "8", "--csv", "{bad}"], ["montecarlo", "--n", "8", "--plot-dir", "{bad}"],
    ["sweep", "comparator.pot_ratio=0.6:0.7:2", "--csv", "{bad}"],
    ["sweep", "comparator.pot_ratio=0.6:0.7:2", "--plot", "{bad}"],
    ["crosscheck", "--plot-dir", "{bad}"],
    ["learn", "--configs", "1", "--no-progress", "--plot", "{bad}"],
    ["heatmap", "--configs", "1", "--no-progress", "--out", "{bad}"],
    ["firmware", "config", "--write", "--output", "{bad}"],
    ["serve", "--pty", "--no-control", "--duration", "0.01", "--events", "{bad}"],
]


def _is_dir_option(cmd: list[str]) -> bool:
    return cmd[-2] == "--plot-dir" and cmd[0] in ("montecarlo", "crosscheck")


def _is_prefix_option(cmd: list[str]) -> bool:
    return cmd[0] == "race" and cmd[-2] in ("--trace", "--events")


@pytest.mark.parametrize("kind", ["no_dir", "under_file", "is_dir", "is_file"])
@pytest.mark.parametrize("cmd", OUTPUTS, ids=lambda c: "-".join(c[:1] + c[-2:-1]))
def test_unwritable_outputs_refused_before_work(tmp_path, cmd, kind):
    """File outputs: a missing folder, a path under a file, a folder. Folder outputs (made
    when missing): a path under a file, an existing file. Prefixes: the first two."""
    (tmp_path / "file").write_text("x")
    (tmp_path / "dir.png").mkdir()  # a folder with a suffix: no ".png" is added to it
    bad = {"no_dir": tmp_path / "missing" / "out.x",
           "under_file": tmp_path / "file" / "out.x",
           "is_dir": tmp_path / "dir.png", "is_file": tmp_path / "file"}[kind]
    valid = {"no_dir": _is_dir_option(cmd), "is_dir": _is_dir_option(cmd)
             or _is_prefix_option(cmd), "is_file": not _is_dir_option(cmd)}
    if valid.get(kind, False):
        return  # a good output path for this option (a made folder, an overwritten file)
    o = run_cli([str(bad) if a == "{bad}" else a for a in cmd], bad=True)
    assert o.kind == "clear_error", o


def test_sweep_integer_axis():
    o = run_cli(["sweep", "brain.averaging=2:8:4"], bad=False)
    assert o.kind == "accepted_valid", o
    o = run_cli(["sweep", "brain.averaging=2:8:5"], bad=True)  # 2, 3.5, ...: not whole
    assert o.kind == "clear_error" and "whole" in o.stderr, o


def test_unreachable_tune_targets_say_why():
    o = run_cli(["tune", "--no-sim", "--trip-temp", "1e6"], bad=True)
    assert o.kind == "clear_error" and "[-40, 150]" in o.stderr, o
    o = run_cli(["tune", "--no-sim", "--trip-temp", "20"], bad=True)
    assert o.kind == "clear_error" and "ambient" in o.stderr, o


def test_montecarlo_too_big_is_refused_with_its_estimate():
    o = run_cli(["montecarlo", "--n", "100000000000"], bad=True)
    assert o.kind == "clear_error" and "estimated" in o.stderr and "MiB" in o.stderr, o


def test_closed_pipe_is_quiet():
    """`reflexsim race --json | head`: the reader is gone before the output; no traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "reflexsim.cli", "race", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert b"Traceback" not in err and proc.returncode in (0, 1), err


@settings(max_examples=25, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]),
                        max_size=20), max_size=4))
def test_arbitrary_argument_lists(argv):
    """Random words after a random command: one clear line, never a traceback or a hang."""
    for cmd in (["race"], ["tune", "--no-sim"], ["sweep"], ["firmware"]):
        o = run_cli([*cmd, *argv], bad=False)
        assert o.kind in ("clear_error", "accepted_valid"), (cmd, argv, o)
