"""Hostile inputs found in the audit after the CLI package landed (issue 14): each was a
traceback, a hang, a silent accept or an unreadable message before its fix. One test per
finding, then hypothesis over the classes they belong to.

The sketch cases build with the real avr-gcc (into a fresh cache folder); everything else
is refused before any work, so the file runs in seconds.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.cli.options import BLOCK_MAX_LINES, error_block, os_error_text
from reflexsim.errors import BuildError
from reflexsim.mcu import build
from reflexsim.mcu.build import build_firmware, prebuilt_firmware

from .tally import run_cli

#: Path options and a command line that reaches each (a wrongly accepted one stays short).
PATH_OPTIONS = [
    (["params"], "--params"), (["params"], "--toml"), (["race"], "--plot"),
    (["race"], "--trace"), (["race"], "--events"), (["race"], "--vcd"),
    (["race", "--engine", "cosim"], "--sketch"), (["race", "--engine", "cosim"], "--elf"),
    (["firmware", "build"], "--sketch"), (["firmware", "build"], "--elf"),
    (["firmware", "build"], "--output-dir"), (["firmware", "config"], "--output"),
    (["montecarlo", "--n", "8"], "--spec"), (["montecarlo", "--n", "8"], "--csv"),
    (["montecarlo", "--n", "8"], "--plot-dir"),
    (["sweep", "comparator.pot_ratio=0.6:0.7:2"], "--csv"),
    (["sweep", "comparator.pot_ratio=0.6:0.7:2"], "--plot"),
    (["verify", "--block", "divider"], "--plot-dir"), (["validate", "--part", "ntc"], "--plot-dir"),
    (["serve", "--pty", "--no-control", "--duration", "0.01"], "--events"),
    (["serve", "--pty", "--no-control", "--duration", "0.01"], "--params"),
    (["tune", "--no-sim", "--trip-temp", "45"], "--params"),
    (["learn", "--configs", "1", "-q"], "--params"), (["learn", "--configs", "1", "-q"], "--plot"),
]


@pytest.mark.parametrize("prefix,option", PATH_OPTIONS, ids=lambda v: str(v))
def test_an_empty_path_is_refused_not_taken_for_no_path(prefix, option):
    """Before: ``--params ''`` ran on the defaults, ``firmware config --output ''`` printed the
    header, ``--sketch ''`` built the project's sketch (an empty string read as "not given").
    After: one line naming the option."""
    for form in ([f"{option}="], [option, ""]):
        o = run_cli([*prefix, *form], bad=True)
        assert o.kind == "clear_error", (form, o)
        assert option in o.stderr and "empty" in o.stderr, o.stderr


@pytest.mark.parametrize("kind", ["no_dir", "under_file", "is_dir"])
def test_params_toml_output_checked(tmp_path, kind):
    """Before: ``params --toml`` into a missing folder or onto a folder was a traceback
    (FileNotFoundError, IsADirectoryError)."""
    (tmp_path / "file").write_text("x")
    bad = {"no_dir": tmp_path / "missing" / "b.toml", "under_file": tmp_path / "file" / "b.toml",
           "is_dir": tmp_path}[kind]
    o = run_cli(["params", "--toml", str(bad)], bad=True)
    assert o.kind == "clear_error" and "--toml" in o.stderr, o


def test_params_toml_to_a_good_path_loads_back(tmp_path):
    o = run_cli(["params", "--set", "comparator.pot_ratio=0.61", "--toml",
                 str(tmp_path / "b.toml")], bad=False)
    assert o.kind == "accepted_valid", o
    o = run_cli(["params", "--params", str(tmp_path / "b.toml"), "--json"], bad=False)
    assert o.kind == "accepted_valid", o


@pytest.mark.parametrize("kind", ["is_file", "under_file"])
def test_firmware_output_dir_checked_before_the_build(tmp_path, kind):
    """Before: ``firmware build --output-dir`` onto a file (FileExistsError) or below one
    (NotADirectoryError) was a traceback, after the whole build."""
    (tmp_path / "file").write_text("x")
    bad = tmp_path / "file" if kind == "is_file" else tmp_path / "file" / "out"
    o = run_cli(["firmware", "build", "--output-dir", str(bad)], bad=True)
    assert o.kind == "clear_error" and "--output-dir" in o.stderr, o


def test_firmware_config_check_of_a_folder_says_so(tmp_path):
    """Before: ``config --check --output DIR`` said DIR "is out of date"."""
    o = run_cli(["firmware", "config", "--check", "--output", str(tmp_path)], bad=True)
    assert o.kind == "clear_error" and "is a directory" in o.stderr, o


def test_a_field_set_twice_is_refused():
    """Before: ``--set f=1 --set f=2`` silently used 2."""
    o = run_cli(["params", "--set", "scenario.ambient_c=20", "--set", "scenario.ambient_c=30"],
                bad=True)
    assert o.kind == "clear_error" and "twice" in o.stderr and "scenario.ambient_c" in o.stderr
    o = run_cli(["params", "--set", "mcu.cmd1_pin=5", "--set", "mcu.cmd2_pin=6"], bad=False)
    assert o.kind in ("accepted_valid", "clear_error"), o  # two fields: not "twice"
    assert "twice" not in o.stderr


def test_sweep_axis_twice_and_unknown_part_named():
    """Before: the same field as two axes ran the grid with the second overriding the first
    (rows that lie about their first column); ``=0:1:2`` said `` = None: unknown parameter``."""
    o = run_cli(["sweep", "comparator.pot_ratio=0.6:0.7:2", "comparator.pot_ratio=0.6:0.7:2"],
                bad=True)
    assert o.kind == "clear_error" and "two axes" in o.stderr, o
    for axis in ("=0:1:2", "engine.x=0:1:2", ".x=0:1:2"):
        o = run_cli(["sweep", axis], bad=True)
        assert o.kind == "clear_error" and "PART one of" in o.stderr and "scenario" in o.stderr
    o = run_cli(["sweep", "scenario.x=0:1:2"], bad=True)
    assert o.kind == "clear_error" and "ambient_c" in o.stderr, o


@pytest.mark.parametrize("host", ["", " "])
def test_serve_empty_host_is_not_every_interface(host):
    """Before: ``serve --tcp 0 --host ''`` listened on every interface (the socket API's
    meaning of an empty host), widening the 127.0.0.1 default without a word."""
    o = run_cli(["serve", "--tcp", "0", "--host", host, "--no-control", "--fast",
                 "--duration", "0.01"], bad=True)
    assert o.kind == "clear_error" and "--host" in o.stderr, o


# ------------------------------------------------------------------------------ sketches
@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fw-cache")


def _sketch(root: Path, name: str, data: bytes) -> Path:
    d = root / name
    d.mkdir()
    (d / f"{name}.ino").write_bytes(data)
    return d


@pytest.mark.parametrize("name,data,words", [
    ("binary", bytes(range(256)) * 4, "not UTF-8"),
    ("latin1", b"void setup() {}\nvoid loop() {} // \xe9t\xe9\n", "not UTF-8"),
    ("empty", b"", "is empty"),
    ("blank", b"\n \t\n", "is empty"),
])
def test_sketch_that_is_not_source_is_one_line(tmp_path, monkeypatch, cache, name, data, words):
    """Before: a binary sketch was a UnicodeDecodeError traceback; an empty one the linker's
    "undefined reference to setup" from inside the Arduino core."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = _sketch(tmp_path, name, data)
    o = run_cli(["firmware", "build", "--sketch", str(d)], bad=True)
    assert o.kind == "clear_error" and words in o.stderr and str(d) in o.stderr, o


def test_compiler_errors_reach_the_user_as_one_readable_block(tmp_path, monkeypatch, cache):
    """Before: the diagnostics were squeezed into one line with literal ``\\n`` escapes.
    After: a first line, then the compiler's lines (file:line:col, the source line, the caret)
    indented as one block; exit 2, no traceback."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = _sketch(tmp_path, "broken", b"void setup() { undefined_call(1); }\nvoid loop() {\n")
    o = run_cli(["firmware", "build", "--sketch", str(d)], bad=False)
    lines = o.stderr.rstrip("\n").splitlines()
    assert o.rc == 2 and "Traceback" not in o.stderr, o
    assert lines[0].startswith("reflexsim: error: ") and "\\n" not in o.stderr, lines
    assert len(lines) >= 3 and all(ln.startswith("  | ") for ln in lines[1:]), lines
    assert any(f"{d / 'broken.ino'}:1:" in ln and "undefined_call" in ln for ln in lines), lines


def test_a_compiler_that_does_not_finish_is_stopped(tmp_path, monkeypatch, cache):
    """A tool call past :data:`~reflexsim.mcu.build.TOOL_TIMEOUT_S` is a BuildError naming
    the limit, not a hang (the limit lowered so that the real avr-g++ cannot make it)."""
    monkeypatch.setattr(build, "TOOL_TIMEOUT_S", 0.001)
    d = _sketch(tmp_path, "slow", b"void setup() {}\nvoid loop() {}\n")
    with pytest.raises(BuildError, match=r"took more than 0\.001 s"):
        build_firmware(None, cache=cache, sketch_dir=d, force=True)


def test_elf_that_is_a_folder_says_so(tmp_path):
    with pytest.raises(BuildError, match="is a directory"):
        prebuilt_firmware(tmp_path)


# ------------------------------------------------------------------------ error rendering
@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(st.text(max_size=400), st.integers(1, 60))
def test_error_block_is_printable_and_bounded(message, max_lines):
    """Any message (control characters, carriage returns, thousands of lines) renders as a
    first line plus at most ``max_lines`` indented lines and one "more lines" count."""
    out = error_block(message, max_lines).split("\n")
    assert out[0].startswith("reflexsim: error: ")
    assert all(line.isprintable() for line in out)
    assert all(line.startswith("  | ") for line in out[1:])
    assert len(out) <= max_lines + 2
    n_rest = max(len(message.strip().splitlines()) - 1, 0)
    assert len(out) - 1 == min(n_rest, max_lines) + (n_rest > max_lines)


def test_error_block_default_keeps_the_first_lines():
    msg = "avr-g++ failed\n" + "\n".join(f"line {i}" for i in range(100))
    out = error_block(msg).split("\n")
    assert out[1] == "  | line 0" and out[BLOCK_MAX_LINES] == f"  | line {BLOCK_MAX_LINES - 1}"
    assert out[-1] == f"  | ... {100 - BLOCK_MAX_LINES} more lines"


def test_os_error_names_the_file(tmp_path):
    try:
        open(tmp_path / "missing" / "x")  # noqa: SIM115 - the real error is the point
    except OSError as exc:
        text = os_error_text(exc)
    assert str(tmp_path / "missing" / "x") in text and "No such file" in text


# --------------------------------------------------------------------------- properties
_FIELDS = ["scenario.ambient_c", "scenario.object_temp_c", "comparator.pot_ratio",
           "brain.averaging", "mcu.cmd1_pin"]


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(st.lists(st.tuples(st.sampled_from(_FIELDS),
                          st.sampled_from(["", "=", "0.5", "30", "1k", "nan", "-1", "7", "é"])),
                min_size=1, max_size=4))
def test_any_set_list_is_a_board_or_one_line(items):
    """Any ``--set`` list: a board, or one line; a field given twice is always refused."""
    o = run_cli(["params", "--json", *(f"--set={f}={v}" for f, v in items)], bad=False)
    assert o.kind in ("accepted_valid", "clear_error"), o
    names = [f for f, _ in items]
    if len(set(names)) < len(names):
        assert o.kind == "clear_error", o


@pytest.mark.parametrize("host", ["é", "999.999.1.1", "a b", "x\x00y", "-", "." * 300,
                                  "é" * 70, "a" * 300])
def test_a_host_that_is_no_address_is_refused_before_the_firmware(host):
    """Before: a bad ``--host`` surfaced only after the firmware was built and loaded, and
    a NUL byte (TypeError) or an overlong name (UnicodeError from the idna codec) escaped the
    port's OSError handler as a traceback."""
    o = run_cli(["serve", "--tcp", "0", "--host", host, "--elf", "/nonexistent.elf",
                 "--no-control", "--fast", "--duration", "0.01"], bad=True)
    assert o.kind == "clear_error" and "--host" in o.stderr and "--elf" not in o.stderr, o


def test_exit_codes_in_a_real_process(tmp_path):
    """The console entry point, not just :func:`main`: exit 2 and one line, no traceback."""
    cases = [["params", "--toml", str(tmp_path / "missing" / "x.toml")],
             ["params", "--params="], ["params", "--set", "scenario.ambient_c=1",
                                      "--set", "scenario.ambient_c=2"]]
    for argv in cases:
        p = subprocess.run([sys.executable, "-m", "reflexsim.cli", *argv], capture_output=True,
                           text=True, timeout=120, env={**os.environ, "COLUMNS": "80"})
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, (argv, p.stderr)
        assert "Traceback" not in p.stderr


@settings(max_examples=100, deadline=None, derandomize=True, database=None)
@given(st.text(st.characters(codec="utf-8", exclude_categories=["Cs", "Cc"]), min_size=1,
               max_size=30), st.text(st.characters(codec="utf-8", exclude_categories=["Cs",
                                                                                      "Cc"]),
                                     min_size=1, max_size=30))
def test_avrdude_line_keeps_port_and_path_one_argument_each(port, path):
    """Before: ``firmware build --port 'x; rm -rf ~'`` printed a flash command that a pasting
    user's shell would split at the ``;``. After: each is one shell word."""
    import shlex

    from reflexsim.mcu.build import avrdude_command

    words = shlex.split(avrdude_command(path, port))
    assert words[words.index("-P") + 1] == port
    assert words[words.index("-U") + 1] == f"flash:w:{path}:i"


def test_firmware_build_refuses_an_empty_port():
    o = run_cli(["firmware", "build", "--port", ""], bad=True)
    assert o.kind == "clear_error" and "--port" in o.stderr, o


def test_a_dangling_symlink_output_is_refused(tmp_path):
    """Before: ``firmware config --output LINK`` (LINK pointing into a missing folder) passed
    the writability check and failed in ``write_text`` with a FileNotFoundError traceback."""
    link = tmp_path / "link.h"
    link.symlink_to(tmp_path / "missing" / "x.h")
    for argv in (["firmware", "config", "--output", str(link)],
                 ["params", "--toml", str(link)], ["race", "--vcd", str(link)]):
        o = run_cli(argv, bad=True)
        assert o.kind == "clear_error" and "symbolic link" in o.stderr, o


def test_an_os_error_no_check_foresaw_is_one_line(monkeypatch, tmp_path):
    """The net in :func:`reflexsim.cli.main`: a real OSError raised inside a handler (here
    ``params``' handler replaced by one that opens a missing file) prints one line naming
    the file and exits 2."""
    from reflexsim.cli import params as params_cli

    def handler(args):
        open(tmp_path / "gone" / "f.txt")  # noqa: SIM115

    monkeypatch.setattr(params_cli, "_params", handler)
    o = run_cli(["params"], bad=True)
    assert o.kind == "clear_error" and str(tmp_path / "gone") in o.stderr, o


def test_a_sketch_that_loops_forever_ends_and_says_why(tmp_path, monkeypatch, cache):
    """A sketch whose setup() never returns (so it never reads, reports or drives) on
    ``race --engine cosim``: the race ends (the bead settles; no hang) and the brain's reason
    says the firmware never detected a bead above its threshold. Before: "bead settles at
    60.0 °C, the firmware trips at 40.0 °C" as if that explained a no_trip."""
    import json

    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = _sketch(tmp_path, "forever", b"void setup() { for (;;) { } }\nvoid loop() {}\n")
    o = run_cli(["race", "--engine", "cosim", "--sketch", str(d), "--json"], bad=False)
    assert o.kind == "accepted_valid", o
    race = json.loads(o.stdout)
    assert race["brain"]["outcome"] == "no_trip", race["brain"]
    assert "never detected" in race["brain"]["reason"], race["brain"]
    assert race["reflex"]["outcome"] == "released"  # the analog reflex does not need it


#: Places no process may write, whatever its permission bits say (root included): procfs and
#: sysfs refuse new files.
READ_ONLY = [("/proc/reflexsim-x.toml", "file"), ("/sys/reflexsim-x.csv", "file"),
             ("/sys/kernel", "dir")]


@pytest.mark.skipif(not os.path.isdir("/sys/kernel"), reason="needs Linux procfs and sysfs")
@pytest.mark.parametrize("path,kind", READ_ONLY)
def test_read_only_locations_are_refused_before_work(path, kind):
    """Before: as root, ``montecarlo --csv /sys/x.csv`` ran every variant, then died with a
    PermissionError traceback (the permission bits said writable)."""
    cmds = ([["params", "--toml", path], ["montecarlo", "--n", "8", "--csv", path],
             ["race", "--vcd", path]] if kind == "file"
            else [["montecarlo", "--n", "8", "--plot-dir", path],
                  ["verify", "--block", "divider", "--plot-dir", path]])
    for argv in cmds:
        o = run_cli(argv, bad=True)
        assert o.kind == "clear_error" and path in o.stderr and "variant" not in o.stderr, o


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_a_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        for argv in (["params", "--toml", str(ro / "b.toml")],
                     ["montecarlo", "--n", "8", "--plot-dir", str(ro / "plots")]):
            o = run_cli(argv, bad=True)
            assert o.kind == "clear_error" and str(ro) in o.stderr, o
    finally:
        ro.chmod(0o700)


def test_the_writability_probe_leaves_nothing_behind(tmp_path):
    """The checks open each output as the command will; a run refused after them (here the
    work estimate of a huge Monte Carlo) leaves no new file and no changed one behind."""
    old = tmp_path / "old.csv"
    old.write_text("kept")
    for csv in (tmp_path / "new.csv", old):
        o = run_cli(["montecarlo", "--n", "100000000000", "--csv", str(csv), "--plot-dir",
                     str(tmp_path / "plots")], bad=True)
        assert o.kind == "clear_error" and "estimated" in o.stderr, o
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["old.csv", "plots"]
    assert old.read_text() == "kept"


_WORDS = st.one_of(
    st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=12),
    st.sampled_from(["--set", "--params", "--toml", "--json", "--csv", "--plot-dir", "--n",
                     "--seed", "--output", "--check", "--write", "--outputs", "=", "", "-",
                     "--", "nan", "scenario.ambient_c=", "--set=a.b=1", "/", "/dev/zero"]))


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(st.lists(_WORDS, max_size=5))
def test_arbitrary_words_after_more_commands(tmp_path_factory, argv):
    """Random words (options of other commands among them) after ``params``, ``firmware
    config`` and a small ``montecarlo``: one clear line, or a valid run; never a traceback, a
    hang, or a file written outside the test's folder."""
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))  # a relative output name lands in there
    try:
        for cmd in (["params"], ["firmware", "config"], ["montecarlo", "--n", "8", "-q"]):
            if cmd[0] == "firmware" and "--write" in argv and "--output" not in argv:
                continue  # a valid --write would rewrite the project's header
            o = run_cli([*cmd, *argv], bad=False)
            assert o.kind in ("clear_error", "accepted_valid"), (cmd, argv, o)
    finally:
        os.chdir(here)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads a chmod 000 file")
def test_unreadable_inputs_are_one_line(tmp_path):
    """chmod 000 on a parameter file, a Monte Carlo spec, a vendor model and a sketch file:
    one line naming the file (the read's PermissionError never escapes)."""
    toml = tmp_path / "b.toml"
    toml.write_text("[scenario]\nambient_c = 20.0\n")
    lib = tmp_path / "m.lib"
    lib.write_text(".model 2N7000 NMOS(VTO=2.1 KP=0.1)\n")
    sk = _sketch(tmp_path, "sk", b"void setup() {}\nvoid loop() {}\n")
    ino = sk / "sk.ino"
    for f in (toml, lib, ino):
        f.chmod(0)
    try:
        for argv, name in ((["params", "--params", str(toml)], toml),
                           (["montecarlo", "--n", "8", "--spec", str(toml)], toml),
                           (["validate", "-q", "--model", f"2n7000={lib}"], lib),
                           (["firmware", "build", "--sketch", str(sk)], ino)):
            o = run_cli(argv, bad=True)
            assert o.kind == "clear_error" and str(name) in o.stderr, (argv, o)
    finally:
        for f in (toml, lib, ino):
            f.chmod(0o644)
