"""Hostile and off-default inputs on the rest of the surface (issue round 5): ``--params``
files, the output files (``--trace``, ``--events``, ``--vcd``, ``--plot``, ``firmware config
--output``), ``firmware build --sketch`` folders, ``serve`` and ``race --engine cosim`` with
sketches that do little. Every input is one table row: exit 0 with the effect asked for, or
one line naming the option or parameter (with its unit and range where it has them), exit
2; never a traceback or a hang (:func:`~tests.fuzz.tally.run_cli` stops a run past
``HANG_S``). Hypothesis then draws from the classes the rows belong to.

Rows marked "before:" were a traceback, a silent accept or a misleading line before this
round's fixes.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from reflexsim.params import TOML_MAX_BYTES, BoardParams

from .tally import run_cli

GOOD_INO = b"void setup() {}\nvoid loop() {}\n"


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


# ------------------------------------------------------------------ --params files
#: (row id, file bytes or a maker, words the error must hold; None: valid).
PARAMS_FILES = [
    ("empty", b"", None),
    ("only_comments", b"# nothing\n\n", None),
    ("utf8_bom", b"\xef\xbb\xbf[comparator]\npot_ratio = 0.61\n", None),  # before: invalid TOML
    ("utf16_le", "[comparator]\npot_ratio = 0.61\n".encode("utf-16"), ["UTF-16", "UTF-8"]),
    ("utf16_be", b"\xfe\xff" + "[comparator]\n".encode("utf-16-be"), ["UTF-16"]),
    ("binary", bytes(range(256)), ["not UTF-8"]),
    ("nul_bytes", b"[comparator]\x00\n", ["not valid TOML"]),
    ("syntax", b"[comparator\npot", ["not valid TOML", "line 1"]),
    ("table_twice", b"[comparator]\npot_ratio=0.6\n[comparator]\n", ["not valid TOML"]),
    ("unknown_table", b"[nosuch]\nx = 1\n", ["nosuch", "unknown table", "comparator"]),
    ("key_outside_table", b"pot_ratio = 0.6\n", ["pot_ratio", "unknown table"]),
    ("unknown_key", b"[comparator]\npot = 0.6\n", ["comparator.pot", "pot_ratio"]),
    ("subtable", b"[comparator.sub]\nx = 1\n", ["comparator.sub", "unknown parameter"]),
    ("array_of_tables", b"[[comparator]]\npot_ratio = 0.6\n", ["comparator", "table"]),
    # before: "must be a number in 1", without the range
    ("bool_for_number", b"[comparator]\npot_ratio = true\n",
     ["comparator.pot_ratio", "(0, 1)"]),
    ("array_for_number", b"[comparator]\npot_ratio = [1, 2]\n",
     ["comparator.pot_ratio", "(0, 1)"]),
    ("table_for_number", b"[comparator]\npot_ratio = {a = 1}\n",
     ["comparator.pot_ratio", "(0, 1)"]),
    ("datetime_for_seconds", b"[scenario]\nduration_s = 1979-05-27T07:32:00Z\n",
     ["scenario.duration_s", "s"]),
    ("text_for_number", b"[comparator]\npot_ratio = \"abc\"\n",
     ["comparator.pot_ratio", "(0, 1)"]),
    ("nan", b"[comparator]\npot_ratio = nan\n", ["comparator.pot_ratio", "finite"]),
    ("inf", b"[timer555]\nc_timing_f = inf\n", ["timer555.c_timing_f", "F"]),
    ("out_of_range", b"[timer555]\nsupply_v = 30.0\n", ["timer555", "V"]),
    ("fraction_for_int", b"[mcu]\nuart_baud = 115200.5\n", ["mcu.uart_baud", "Bd"]),
    ("int_for_pin", b"[mcu]\ncmd1_pin = 5\n", ["mcu.cmd1_pin", "'D5'"]),
    ("pin_twice", b"[mcu]\ncmd2_pin = \"D5\"\n", ["mcu", "D5"]),
    ("number_for_flag", b"[hbridge]\noverride_enabled = 1\n", ["hbridge.override_enabled",
                                                                "true or false"]),
    ("huge", lambda p: p.write_bytes(b"#" * (TOML_MAX_BYTES + 1)), ["bytes", "at most"]),
    ("directory", lambda p: p.mkdir(), ["is a directory"]),
    ("fifo", _fifo, ["not a regular file"]),
    ("missing", lambda p: None, ["file not found"]),
    ("dangling_link", lambda p: p.symlink_to(p.parent / "nowhere"), ["not found"]),
]


@pytest.mark.parametrize("name,content,words", PARAMS_FILES, ids=[r[0] for r in PARAMS_FILES])
def test_params_file(tmp_path, name, content, words):
    path = tmp_path / "board.toml"
    if callable(content):
        content(path)
    else:
        path.write_bytes(content)
    o = run_cli(["params", "--params", str(path), "--json"], bad=words is not None)
    if words is None:
        assert o.kind == "accepted_valid", o
        got = {r["name"]: r["value"] for r in json.loads(o.stdout)}
        want = 0.61 if b"0.61" in content else BoardParams().comparator.pot_ratio
        assert got["comparator.pot_ratio"] == want
        return
    assert o.kind == "clear_error", o
    for w in words:
        assert w in o.stderr, (w, o.stderr)


#: A TOML value of each type tomllib can produce.
_toml_values = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-10**30, 10**30).map(str), st.booleans().map(lambda b: "true" if b else "false"),
    st.text(st.characters(codec="utf-8", exclude_categories=("Cc", "Cs"),
                          exclude_characters='"\\'), max_size=12)
    .map(lambda s: f'"{s}"'),
    st.sampled_from(["[]", "[1, 2]", "{}", "{a = 1}", "1979-05-27", "07:32:00", "nan", "-inf",
                     '"4.7n"', '"100k"', '"10 kΩ"', '"D5"', '"A0"']),
)
_fields = [f"{s.name}.{k.name}" for s in dataclasses.fields(BoardParams)
           for k in dataclasses.fields(getattr(BoardParams(), s.name))]


@settings(max_examples=60, deadline=None, database=None)
@given(field=st.sampled_from(_fields + ["comparator.nosuch", "nosuch.x"]), value=_toml_values)
@example(field="comparator.pot_ratio", value="true")
@example(field="hbridge.override_enabled", value='"yes"')
@example(field="mcu.thermistor_adc", value="true")
def test_any_toml_value_is_taken_or_named(tmp_path_factory, field, value):
    """One field, any TOML value: exit 0 and ``params`` shows the value taken, or one line
    that names the field."""
    section, key = field.split(".")
    path = tmp_path_factory.mktemp("toml") / "b.toml"
    path.write_text(f"[{section}]\n{key} = {value}\n", encoding="utf-8")
    o = run_cli(["params", "--params", str(path), "--json"], bad=False)
    assert o.kind in ("clear_error", "accepted_valid"), o
    if o.kind == "clear_error":
        assert field in o.stderr or section in o.stderr, o.stderr
    else:
        assert "nosuch" not in field  # an unknown name is never taken


@settings(max_examples=40, deadline=None, database=None)
@given(data=st.binary(max_size=300))
@example(data=b"\xef\xbb\xbf")
@example(data=b"\xff\xfe")
def test_any_bytes_as_a_params_file(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("bytes") / "b.toml"
    path.write_bytes(data)
    o = run_cli(["params", "--params", str(path)], bad=False)
    assert o.kind in ("clear_error", "accepted_valid"), o


# ------------------------------------------------------------------ output files
def _out_rows():
    rows = []
    for opt, arg in (("--trace", "p"), ("--events", "p"), ("--vcd", "p.vcd"),
                     ("--plot", "p.png")):
        rows += [
            (opt, "missing_folder", f"nodir/{arg}", "does not exist"),
            (opt, "below_a_file", f"afile/{arg}", "is a file, not a directory"),  # before:
            (opt, "proc", f"/proc/{arg}", opt),              # "directory afile does not exist"
        ]
    rows += [
        ("--vcd", "directory", "adir", "is a directory"),
        ("--vcd", "fifo", "fifo", "not a regular file"),
        ("--vcd", "device", "/dev/full", "not a regular file"),
        ("--vcd", "dangling_link", "dangling", "does not exist"),
        ("--trace", "prefix_is_a_folder", "adir/", "PREFIX ends in a file name"),  # before:
        ("--events", "prefix_is_a_folder", "adir/", "PREFIX ends in a file name"),  # hidden
        ("--trace", "target_is_a_folder", "tdir", "is a directory"),              # .csv files
        ("--events", "target_is_a_fifo", "efifo", "not a regular file"),
        ("--plot", "directory", "adir", "is a directory"),
    ]
    return rows


OUT_ROWS = _out_rows()


@pytest.fixture()
def outdir(tmp_path) -> Path:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    (tmp_path / "tdir.reflex.csv").mkdir()
    _fifo(tmp_path / "fifo")
    _fifo(tmp_path / "efifo.reflex.jsonl")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    return tmp_path


@pytest.mark.parametrize("opt,name,arg,words", OUT_ROWS, ids=[f"{r[0]}-{r[1]}" for r in OUT_ROWS])
def test_bad_output_path_is_refused_before_the_run(outdir, monkeypatch, opt, name, arg, words):
    monkeypatch.chdir(outdir)
    o = run_cli(["race", opt, arg], bad=True)
    assert o.kind == "clear_error" and words in o.stderr and opt in o.stderr, o
    assert sorted(p.name for p in outdir.iterdir()) == sorted(
        ["afile", "adir", "tdir.reflex.csv", "fifo", "efifo.reflex.jsonl", "dangling"])
    assert list((outdir / "adir").iterdir()) == []


def test_existing_outputs_are_replaced(outdir, monkeypatch):
    """An existing file is written over (as every command line tool does), whole."""
    monkeypatch.chdir(outdir)
    for f in ("run.reflex.csv", "run.brain.jsonl", "run.vcd"):
        (outdir / f).write_text("old contents that are longer than nothing\n" * 1000)
    o = run_cli(["race", "--trace", "run", "--events", "run", "--vcd", "run.vcd"], bad=False)
    assert o.kind == "accepted_valid", o
    assert (outdir / "run.reflex.csv").read_text().startswith("t_s,")
    assert "old contents" not in (outdir / "run.brain.jsonl").read_text()
    assert (outdir / "run.vcd").read_text().startswith("$")


CONFIG_ROWS = [
    ("binary", lambda p: p.write_bytes(b"\xff\xfe\x00"), "not UTF-8"),  # before: traceback
    ("fifo", _fifo, "not a regular file"),                    # before: "fifo is out of date"
    ("directory", lambda p: p.mkdir(), "is a directory"),
    ("huge", lambda p: p.write_bytes(b"/" * ((1 << 20) + 1)), "bytes"),
    ("missing", lambda p: None, "does not exist"),            # before: "is out of date"
    ("stale", lambda p: p.write_text("#define RG_X 1\n"), "is out of date"),
]


@pytest.mark.parametrize("name,make,words", CONFIG_ROWS, ids=[r[0] for r in CONFIG_ROWS])
def test_firmware_config_check_of_any_file(tmp_path, name, make, words):
    path = tmp_path / "reflex_config.h"
    make(path)
    o = run_cli(["firmware", "config", "--check", "--output", str(path)], bad=True)
    assert o.kind == "clear_error" and words in o.stderr, o


def test_firmware_config_written_then_checked(tmp_path):
    path = tmp_path / "reflex_config.h"
    assert run_cli(["firmware", "config", "--output", str(path)], bad=False).kind \
        == "accepted_valid"
    o = run_cli(["firmware", "config", "--check", "--output", str(path)], bad=False)
    assert o.kind == "accepted_valid" and "up to date" in o.stdout, o


# ------------------------------------------------------------------ sketch folders
@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fw-cache5")


SKETCH_ROWS = [
    ("ino_is_a_folder", lambda d: (d / f"{d.name}.ino").mkdir(), "is not a regular file"),
    ("ino_is_a_fifo", lambda d: _fifo(d / f"{d.name}.ino"), "is not a regular file"),
    ("no_ino", lambda d: (d / "README.txt").write_text("x"), "no .ino file"),
    ("two_ino_none_named", lambda d: [(d / n).write_bytes(GOOD_INO) for n in ("a.ino",
                                                                             "b.ino")],
     "(a.ino, b.ino)"),
]


@pytest.mark.parametrize("name,make,words", SKETCH_ROWS, ids=[r[0] for r in SKETCH_ROWS])
def test_sketch_folder_without_a_sketch(tmp_path, monkeypatch, cache, name, make, words):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = tmp_path / "sk"
    d.mkdir()
    make(d)
    o = run_cli(["firmware", "build", "--sketch", str(d)], bad=True)
    assert o.kind == "clear_error" and words in o.stderr and str(d) in o.stderr, o


@pytest.mark.parametrize("folder", ["with space", "ünïcödé", "semi;colon$(x)", "-leading-dash",
                                    "quote'\"", "n" * 200])
def test_sketch_folder_with_an_odd_name_builds(tmp_path, monkeypatch, cache, folder):
    """A FIFO and a folder beside the main .ino are ignored, not opened (a FIFO would wait
    for a writer for ever)."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = tmp_path / folder
    d.mkdir()
    (d / f"{folder}.ino").write_bytes(GOOD_INO)
    _fifo(d / "extra.h")
    (d / "sub.cpp").mkdir()
    o = run_cli(["firmware", "build", f"--sketch={d}", "--json"], bad=False)
    assert o.kind == "accepted_valid", o
    assert json.loads(o.stdout)["sketch"] == folder


def test_a_sketch_that_never_reads_the_adc_races_in_bounded_time(tmp_path, monkeypatch, cache):
    """No ADC read, no outputs, the longest ``--duration`` allowed (10⁷ s): the run still
    ends (the brain's run settles: nothing can happen any more), exit 0, and says why the
    brain never detected and which pins the sketch never drove."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = tmp_path / "idle"
    d.mkdir()
    (d / "idle.ino").write_bytes(GOOD_INO)
    o = run_cli(["race", "--engine", "cosim", "--sketch", str(d), "--duration", "1e7",
                 "--json"], bad=False)
    assert o.kind == "accepted_valid", o
    out = json.loads(o.stdout)
    assert out["reflex"]["outcome"] == "released" and out["brain"]["outcome"] == "no_trip"
    assert any("never makes D5 an output" in w for w in out["warnings"])
    for bad in ("1e8", "nan", "-1", "0"):
        o = run_cli(["race", "--engine", "cosim", "--sketch", str(d), "--duration", bad],
                    bad=True)
        assert o.kind == "clear_error" and "duration" in o.stderr and " s" in o.stderr, o


# ------------------------------------------------------------------ serve
SERVE_ROWS = [
    (["--duration", "1e12"], "--duration"), (["--duration", "nan"], "--duration"),
    (["--duration", "0"], "--duration"), (["--speed", "0"], "--speed"),
    (["--speed", "-1"], "--speed"), (["--speed", "inf"], "--speed"),
    (["--tcp", "70000"], "--tcp"), (["--tcp", "-1"], "--tcp"),
    (["--tcp", "0", "--host", "nosuch.invalid"], "--host"),
    (["--object-temp", "nan"], "--object-temp"), (["--contact-delay", "-1"], "--contact-delay"),
    (["--ambient", "1e9"], "--ambient"),
]


@pytest.mark.parametrize("args,option", SERVE_ROWS, ids=[" ".join(r[0]) for r in SERVE_ROWS])
def test_serve_refuses_bad_options_in_one_line(args, option):
    transport = [] if "--tcp" in args else ["--pty"]
    o = run_cli(["serve", *transport, "--fast", "--no-control", *args], bad=True)
    assert o.kind == "clear_error" and option in o.stderr, o


def test_serve_runs_a_sketch_with_an_odd_folder_name(tmp_path, monkeypatch, cache):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(cache))
    d = tmp_path / "my sketch (v2)"
    shutil.copytree(Path(__file__).resolve().parents[1] / "mcu" / "data" / "sketches"
                    / "watchdog_loop", d)
    o = run_cli(["serve", "--pty", "--fast", "--duration", "0.05", "--no-control",
                 "--sketch", str(d), "--events", str(tmp_path / "ev.jsonl")], bad=False)
    assert o.kind == "accepted_valid", o
    assert (tmp_path / "ev.jsonl").is_file()
