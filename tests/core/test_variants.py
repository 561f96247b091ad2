"""A board variant built by composition (examples/two_thermistors.py): a second bead on the
other finger, its comparator wired-OR with the first onto the 555's trigger node."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from dataclasses import replace
from functools import partial
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import comparator as cmp
from reflexsim.blocks import thermal as th
from reflexsim.blocks import thermistor as ntc
from reflexsim.board import ReflexBoard
from reflexsim.params import BoardParams
from reflexsim.race import run_race
from reflexsim.simulation import simulate

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "two_thermistors.py"
_spec = importlib.util.spec_from_file_location("two_thermistors", EXAMPLE)
two = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(two)

#: Edge-time agreement with a closed form (s): the engine root-finds with xtol 1e-15 s and
#: the response delay's brentq with xtol 1e-15 s; 1 ns leaves room for the float rounding
#: of a trip at ~1 s.
ATOL_EDGE_S = 1e-9
#: Each run's cap (s): every trip the strategies below can draw happens by then (a 40 °C
#: object crosses the 39.6 °C trip 3.6 s after the contact at 0.2 s).
DURATION_S = 5.0

FINGER_C = st.floats(26.0, 90.0, allow_nan=False)


def _board(t1: float) -> BoardParams:
    p = BoardParams()
    return replace(p, scenario=replace(p.scenario, object_temp_c=t1, duration_s=DURATION_S))


def _variant(t2: float):
    return partial(two.two_thermistor_board, finger2_temp_c=t2)


def _trip_time_s(p: BoardParams, object_c: float) -> float:
    """Closed-form comparator output switch for a bead touching an object at ``object_c``:
    the bead's exponential crosses the trip temperature, then the response delay runs."""
    sc, v = p.scenario, p.supply.logic_v
    ib = p.comparator.bias_current_a
    t_star = float(ntc.divider_temperature_c(cmp.trip_threshold_v(v, p.comparator), v, ib,
                                             p.thermistor))
    if object_c <= t_star:
        return math.inf
    t_cross = sc.contact_s + th.crossing_delay_s(sc.ambient_c, object_c,
                                                 p.thermal.tau_contact_s, t_star)
    slope = float(ntc.divider_slope_v_per_k(t_star, v, ib, p.thermistor))
    return t_cross + cmp.response_delay_s(slope * (object_c - t_star),
                                          p.thermal.tau_contact_s, p.comparator)


@settings(max_examples=12, deadline=None)
@given(t1=FINGER_C, t2=FINGER_C)
def test_the_or_board_trips_on_the_hotter_finger_at_its_closed_form_time(t1, t2):
    p = _board(t1)
    res = simulate(p, brain=False, record=False, until="duration", board=_variant(t2))
    expected = min(_trip_time_s(p, t1), _trip_time_s(p, t2))
    trip = res.events.first("comparator.trip")
    if expected > DURATION_S:
        assert trip is None
    else:
        assert trip is not None and trip.t_s == pytest.approx(expected, abs=ATOL_EDGE_S)
        fire = res.events.first("monostable.fire")
        assert fire is not None and fire.t_s > trip.t_s  # the shared node drove the trigger


@settings(max_examples=8, deadline=None)
@given(t1=st.floats(45.0, 90.0), t2=FINGER_C)
def test_the_or_board_releases_no_later_than_the_paper_board(t1, t2):
    p = _board(t1)
    paper = run_race(p, record=False).reflex
    variant = run_race(p, record=False, board=_variant(t2)).reflex
    assert paper.outcome == variant.outcome == "released"
    # Both boards share every event up to the later bead's trip, so equal when finger 2 is
    # the cooler one; 1e-12 s is the float rounding of the shared instants.
    assert variant.release_s <= paper.release_s + 1e-12
    if t2 > t1 + 1.0:  # a clearly hotter second finger trips, so releases, strictly earlier
        assert variant.release_s < paper.release_s


def test_nothing_trips_with_both_fingers_at_ambient():
    p = BoardParams()
    amb = p.scenario.ambient_c
    p = replace(p, scenario=replace(p.scenario, object_temp_c=amb))
    race = run_race(p, record=False, board=_variant(amb))
    assert race.reflex.outcome == race.brain.outcome == "no_trip"
    for res in (race.reflex_run, race.brain_run):
        for kind in ("comparator.trip", "monostable.fire", "brain.detect", "release.clear",
                     "reflex.fired"):
            assert not res.events.has(kind), kind


def test_the_variant_records_both_beads():
    p = _board(60.0)
    res = simulate(p, brain=False, until="duration", board=_variant(80.0))
    tr = res.trace
    assert tr.names[:16] == tuple(n for n, _ in ReflexBoard(p).trace_signals)
    t2 = tr["temp_bead2_c"]
    # Bead 2 follows its own object until the release, then cools in air.
    i = int(tr.t_s.searchsorted(res.events.first("release.clear").t_s)) - 1
    expected = 80.0 + (p.scenario.ambient_c - 80.0) * math.exp(
        -(tr.t_s[i] - p.scenario.contact_s) / p.thermal.tau_contact_s)
    assert t2[i] == pytest.approx(expected, rel=1e-12)
    assert tr["temp_bead_c"][i] < t2[i]


def test_the_example_prints_its_table_and_rejects_a_bad_temperature():
    ok = subprocess.run([sys.executable, str(EXAMPLE), "--finger1-temp", "60",
                         "--finger2-temp", "80"], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    rows = [line.split() for line in ok.stdout.splitlines()[2:]]
    assert [r[-1] for r in rows] == ["released"] * 4
    bad = subprocess.run([sys.executable, str(EXAMPLE), "--finger2-temp", "900"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "error: --finger2-temp must be within -40 to 150 °C, not 900"]
