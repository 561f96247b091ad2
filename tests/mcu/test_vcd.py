"""VCD of the behavioural race: analog signals as real variables beside the logic levels,
read back with pyvcd's parser and checked at event times and against the ``--trace`` CSVs."""

from __future__ import annotations

import bisect
from pathlib import Path

import numpy as np
import pytest

from reflexsim.cli import main
from reflexsim.events import EventLog
from reflexsim.mcu.vcd import PS, read_vcd
from reflexsim.params import BoardParams
from reflexsim.trace import Trace

#: pyvcd writes reals with 16 significant digits; float64 carries 15.95: one part in 1e15.
VCD_REAL_RTOL = 1e-15
#: DRV8871 propagation delay from its inputs to the forward state (the bridge model's 1 µs).
BRIDGE_DELAY_MAX_S = 2e-6
ANALOG = ("temp_bead_c", "v_div", "v_threshold", "v_comp", "v_cap", "v_q", "v_qbar",
          "v_motor", "i_motor", "omega_out", "gap_m")
DIGITAL = ("cmd1", "cmd2", "reset_n", "in1", "in2")


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("vcd")
    assert main(["race", "--vcd", str(out / "race.vcd"), "--trace", str(out / "run"),
                 "--events", str(out / "run")]) == 0
    return out


@pytest.fixture(scope="module")
def vcd(written) -> dict:
    return read_vcd(written / "race.vcd")


def _at(vcd: dict, name: str, t_ps: int):
    """Value of ``name`` at ``t_ps`` (its last change at or before)."""
    changes = vcd[f"reflexsim.{name}"]
    i = bisect.bisect_right([c[0] for c in changes], t_ps) - 1
    return changes[i][1]


def _edges(vcd: dict, name: str, level: str) -> list[int]:
    return [t for t, v in vcd[f"reflexsim.{name}"][1:] if v == level]


def test_analog_signals_are_real_variables(written):
    header = (written / "race.vcd").read_text().split("$enddefinitions")[0]
    for run in ("reflex", "brain"):
        for name in ANALOG:
            line = next(ln for ln in header.splitlines() if ln.endswith(f" {run}_{name} $end"))
            assert line.startswith("$var real 64 "), line
        for name in (*DIGITAL, "override"):
            line = next(ln for ln in header.splitlines() if ln.endswith(f" {run}_{name} $end"))
            assert line.startswith("$var wire 1 "), line


def test_values_at_event_times(written, vcd):
    ev = EventLog.from_jsonl((written / "run.reflex.jsonl").read_text())
    p = BoardParams()
    trip = ev.first("comparator.trip")
    t = round(trip.t_s * PS)
    # At the trip the divider meets the threshold: the event's own figure, to 16 digits.
    assert _at(vcd, "reflex_v_div", t) == pytest.approx(trip.data["v_div"], rel=VCD_REAL_RTOL)
    assert _at(vcd, "reflex_v_div", t - 1) < _at(vcd, "reflex_v_div", t)
    # The trip lowers the comparator's reference by its hysteresis (difference of two
    # ~3 V figures: a few ulps, 1e-14 V).
    drop = _at(vcd, "reflex_v_threshold", t - 1) - _at(vcd, "reflex_v_threshold", t)
    assert drop == pytest.approx(p.comparator.hysteresis_v, abs=1e-14)
    # The override starts when Q crosses the bridge input's rising threshold.
    on = ev.first("override.on")
    assert _at(vcd, "reflex_v_q", round(on.t_s * PS)) == pytest.approx(
        p.hbridge.v_in_rise_v, rel=VCD_REAL_RTOL)
    assert _at(vcd, "reflex_override", round(on.t_s * PS)) == "1"
    # IN2 (cmd2 AND not Q) falls after the override starts and the bridge goes forward
    # within its propagation delay.
    fwd = next(e for e in ev.of_kind("bridge.state") if e.data["state"] == "forward")
    in2_fall = next(t for t in _edges(vcd, "reflex_in2", "0") if t >= round(on.t_s * PS))
    assert 0 <= round(fwd.t_s * PS) - in2_fall <= BRIDGE_DELAY_MAX_S * PS
    assert _at(vcd, "reflex_in1", round(fwd.t_s * PS)) == "1"
    # The object falls free at width + clearance.
    clear = ev.first("release.clear")
    assert _at(vcd, "reflex_gap_m", round(clear.t_s * PS)) == pytest.approx(
        p.scenario.object_width_m + p.scenario.release_clearance_m, rel=VCD_REAL_RTOL)


@pytest.mark.parametrize("run", ["reflex", "brain"])
def test_trace_csv_and_vcd_agree(written, vcd, run):
    trace = Trace.from_csv(written / f"run.{run}.csv")
    ps = np.rint(trace.t_s * PS).astype(np.int64)
    last = np.r_[ps[1:] != ps[:-1], True]  # the VCD keeps the last sample of a picosecond
    for name in ANALOG:
        changes = vcd[f"reflexsim.{run}_{name}"]
        times = np.array([c[0] for c in changes])
        values = np.array([c[1] for c in changes], dtype=float)
        idx = np.searchsorted(times, ps[last], side="right") - 1
        np.testing.assert_allclose(values[idx], trace[name][last], rtol=VCD_REAL_RTOL,
                                   atol=0.0, err_msg=name)
    for name in DIGITAL:
        changes = vcd[f"reflexsim.{run}_{name}"]
        times = np.array([c[0] for c in changes])
        levels = np.array([int(c[1]) for c in changes])
        idx = np.searchsorted(times, ps[last], side="right") - 1
        assert np.array_equal(levels[idx], (trace[name][last] > 0.5).astype(int)), name
