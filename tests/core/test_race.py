"""The race of Fig. 4, its JSON, the CLI and the trace type."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reflexsim.cli import main
from reflexsim.events import Event
from reflexsim.trace import Trace, TraceError

#: The paper's claim (Sect. III-B): the reflex releases about twice as fast.
PAPER_MOTION_SPEEDUP = 2.0
PATH_KEYS = {"contact_s", "trip_s", "drive_s", "release_s", "trip_temp_c", "override_s",
             "first_actor", "outcome", "reason", "t_end_s"}


def test_race_reproduces_the_papers_speedup(race):
    d = race.to_dict()
    assert set(d["reflex"]) == PATH_KEYS and set(d["brain"]) == PATH_KEYS
    assert d["speedup_motion"] >= PAPER_MOTION_SPEEDUP
    r, b = d["reflex"], d["brain"]
    assert r["contact_s"] <= r["trip_s"] <= r["drive_s"] < r["release_s"]
    assert b["contact_s"] <= b["trip_s"] <= b["drive_s"] < b["release_s"]
    # The reflex's trip-to-drive chain is analog: microseconds, against the brain's loop.
    assert r["drive_s"] - r["trip_s"] < 10e-6
    assert d["speedup_total"] == pytest.approx(
        (b["release_s"] - b["contact_s"]) / (r["release_s"] - r["contact_s"]))
    assert d["params"]["scenario.object_temp_c"] == 60.0
    assert race.reflex_run.events.has("reflex.fired")
    assert not race.brain_run.events.has("reflex.fired")


def test_trip_temperature_is_the_bead_temperature_at_the_trip(race):
    tr = race.reflex_run.trace
    t = race.reflex.trip_s
    assert race.reflex.trip_temp_c == pytest.approx(tr.value_at("temp_bead_c", t), abs=1e-6)


def test_cli_race_json_and_plot(tmp_path, capsys):
    png = tmp_path / "race.png"
    assert main(["race", "--json", "--plot", str(png), "--object-temp", "70"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["speedup_motion"] >= PAPER_MOTION_SPEEDUP
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args,fragment", [
    (["--object-temp", "nan"], "must be finite"),
    (["--object-temp", "-300"], "(-273.15, 500] degC"),
    (["--duration", "0"], "scenario.duration_s"),
    (["--params", "/nonexistent.toml"], "file not found"),
], ids=["nan", "below-absolute-zero", "zero-duration", "missing-file"])
def test_cli_bad_input_is_one_line_and_nonzero(args, fragment):
    proc = subprocess.run([sys.executable, "-m", "reflexsim.cli", "race", *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert fragment in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_cli_params_file_with_unknown_key(tmp_path, capsys):
    f = tmp_path / "b.toml"
    f.write_text("[comparator]\npot_ration = 0.7\n")
    assert main(["race", "--params", str(f)]) == 2
    assert "comparator.pot_ration" in capsys.readouterr().err


def test_trace_csv_round_trip_and_validation(race):
    tr = race.reflex_run.trace.window(0.74, 0.745)
    back = Trace.from_csv(tr.to_csv())
    assert back.names == tr.names and back.units == tr.units
    np.testing.assert_array_equal(back.data, tr.data)
    with pytest.raises(TraceError, match="'x' is nan at t = 1 s"):
        Trace(np.array([0.0, 1.0]), ("x",), ("V",), np.array([[0.0, np.nan]]))
    with pytest.raises(TraceError, match="non-decreasing"):
        Trace(np.array([1.0, 0.0]), ("x",), ("V",), np.zeros((1, 2)))
    with pytest.raises(KeyError, match="no signal"):
        tr["nope"]


@given(st.floats(allow_nan=False, allow_infinity=False, width=64),
       st.sampled_from(["reflex.fired", "brain.detect", "x.custom"]),
       st.dictionaries(st.text(min_size=1, max_size=5), st.integers() | st.text(max_size=5),
                       max_size=3))
def test_event_json_round_trip(t, kind, data):
    e = Event(t, "board", kind, data)
    assert Event.from_json(e.to_json()) == e


@given(st.text(max_size=60))
def test_event_parser_rejects_garbage_cleanly(line):
    try:
        Event.from_json(line)
    except ValueError:
        pass
