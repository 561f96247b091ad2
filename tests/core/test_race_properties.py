"""Race invariants over the valid parameter space (hypothesis), not only at the defaults.

Each example draws a board: thresholds (potentiometer, firmware threshold, its averaging and
hysteresis), the 555 timing network, the firmware's reset delay and opening drive, the
bridge style and supply, thermal coupling and the scenario. Boards that break a cross-part
rule of :class:`~reflexsim.params.BoardParams` are not valid and are skipped.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from reflexsim.board import ReflexBoard
from reflexsim.brain import firmware_trip_temp_c
from reflexsim.params import BoardParams, with_value
from reflexsim.race import run_race

from ..boards import board_or_reject

#: Slack on time comparisons (s): event times come from root-finding on closed forms to
#: about 1e-12 s; 1 ns is far below any physical delay of the board (the bridge's 1 µs).
TIME_SLACK_S = 1e-9

PROPERTY_SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                             suppress_health_check=[HealthCheck.too_slow,
                                                    HealthCheck.filter_too_much])


@st.composite
def boards(draw, *, object_temp=None):
    """A valid board drawn over the ranges a user tunes (units in the field names)."""
    style = draw(st.sampled_from(["mosfet", "l298"]))
    values = {
        "comparator.pot_ratio": draw(st.floats(0.55, 0.75)),
        "brain.threshold_c": draw(st.floats(30.0, 60.0)),
        "brain.hysteresis_c": draw(st.floats(0.5, 5.0)),
        "brain.averaging": draw(st.integers(1, 16)),
        "brain.reset_delay_s": draw(st.floats(1e-3, 0.5)),
        "brain.drive_duty": draw(st.floats(0.3, 1.0)),
        "brain.open_time_s": draw(st.floats(0.3, 2.0)),
        "timer555.c_timing_f": 10 ** draw(st.floats(-8.0, -5.0)),
        "timer555.r_timing_ohm": 10 ** draw(st.floats(4.0, 6.0)),
        "thermal.tau_contact_s": draw(st.floats(0.3, 5.0)),
        "scenario.ambient_c": draw(st.floats(0.0, 28.0)),
        "scenario.contact_s": draw(st.floats(0.0, 3.0)),
        "supply.motor_v": draw(st.floats(20.0, 30.0)),
    }
    values["scenario.object_temp_c"] = (draw(st.floats(41.0, 150.0)) if object_temp is None
                                        else object_temp(values))
    return board_or_reject(values, with_value(BoardParams(), "hbridge.style", style))


def _thresholds_c(board: BoardParams) -> tuple[float, float]:
    """Steady trip temperatures (°C) of the comparator and the firmware."""
    fw = firmware_trip_temp_c(board)
    return ReflexBoard(board).t_trip_c, math.inf if fw is None else fw


@PROPERTY_SETTINGS
@given(boards(object_temp=lambda v: v["scenario.ambient_c"]))
def test_nothing_trips_with_the_object_at_ambient(board):
    settle = ReflexBoard(board).bead_target_c(True)
    assume(settle < min(_thresholds_c(board)))
    d = run_race(board, record=False).to_dict()
    for path in ("reflex", "brain"):
        x = d[path]
        assert x["outcome"] == "no_trip", x["reason"]
        assert x["trip_s"] is None and x["drive_s"] is None and x["release_s"] is None
        assert f"bead settles at {settle:.1f} °C" in x["reason"]
    assert d["speedup_motion"] is None and d["speedup_total"] is None


def _in_order(*times):
    ts = [t for t in times if t is not None]
    return all(a <= b + TIME_SLACK_S for a, b in zip(ts, ts[1:], strict=False))


@PROPERTY_SETTINGS
@given(boards())
def test_times_of_each_path_are_in_order(board):
    d = run_race(board, record=False).to_dict()
    r, b = d["reflex"], d["brain"]
    # Reflex run: the comparator trips before the override it causes; the first opening
    # drive (whoever gives it) comes no later than the override, the release after both.
    assert _in_order(r["contact_s"], r["trip_s"], r["override_s"], r["release_s"])
    assert _in_order(r["contact_s"], r["drive_s"], r["override_s"])
    assert _in_order(r["drive_s"], r["release_s"])
    assert b["override_s"] is None
    assert _in_order(b["contact_s"], b["trip_s"], b["drive_s"], b["release_s"])
    for x in (r, b):
        if x["release_s"] is not None:
            assert x["drive_s"] is not None and x["outcome"] == "released"
            assert x["release_s"] <= x["t_end_s"] + TIME_SLACK_S
        else:
            assert x["outcome"] in ("no_trip", "no_release", "capped") and x["reason"]
    if r["override_s"] is not None and r["drive_s"] < r["override_s"] - TIME_SLACK_S:
        assert r["first_actor"] == "brain"


@PROPERTY_SETTINGS
@given(boards())
def test_the_reflex_run_never_releases_later_than_the_brain_alone(board):
    """Both runs see the same bead and the same firmware; the reflex run can only add drive
    (the override at the full supply), so it releases no later. The one physical exception:
    the override is cut by the firmware's RESET before the fingers clear and the bridge
    returns to the MCU's brake, losing the motion it had, while the brain alone was already
    opening; the race then warns that the override ended before the release."""
    d = run_race(board, record=False).to_dict()
    r, b = d["reflex"], d["brain"]
    assume(r["outcome"] == "released" and b["outcome"] == "released")
    if r["release_s"] > b["release_s"] + TIME_SLACK_S:
        assert any("override ended" in w for w in d["warnings"]), (r, b)


@PROPERTY_SETTINGS
@given(boards(), st.floats(1.0, 60.0))
def test_an_object_hotter_than_both_thresholds_releases_on_both_paths(board, margin_k):
    hot = max(_thresholds_c(board)) + margin_k
    assume(hot <= 200.0)
    board = with_value(board, "scenario.object_temp_c", hot)
    assume(ReflexBoard(board).bead_target_c(True) > max(_thresholds_c(board)))
    d = run_race(board, record=False).to_dict()
    b = board.brain
    for path in ("reflex", "brain"):
        x = d[path]
        if x["outcome"] == "no_release":
            # The one physical exception: the firmware's opening (drive_duty of the supply
            # for open_time_s) is too weak or too short to open the fingers past the release
            # gap, and the override (reflex run) was cut by the firmware's RESET first.
            assert f"brain drive {b.open_time_s * 1e3:.1f} ms" in x["reason"], x["reason"]
            assert "short of the" in x["reason"]
        else:
            assert x["outcome"] == "released", x["reason"]
    if d["reflex"]["outcome"] == d["brain"]["outcome"] == "released":
        assert d["speedup_motion"] is not None and d["speedup_total"] is not None
        assert d["speedup_motion"] >= 1.0 - 1e-9 or d["warnings"]


# ------------------------------------------------------------------ continuity
#: Relative and absolute slack on a step predicted from the bead's closed form: the
#: comparator's response delay (tens of µs) changes with the overdrive from point to point.
STEP_RTOL, STEP_ATOL_S = 1e-2, 2e-5


def _series(board: BoardParams, name: str, values) -> list[dict]:
    return [run_race(with_value(board, name, float(v)), record=False).to_dict()
            for v in values]


def _crossing_s(board: BoardParams, temp_c: float) -> float:
    """When the bead, heating from ambient at the contact, reaches ``temp_c`` (s)."""
    sc, tau = board.scenario, board.thermal.tau_contact_s
    settle = ReflexBoard(board).bead_target_c(True)
    return sc.contact_s + tau * math.log((settle - sc.ambient_c) / (settle - temp_c))


def _check_steps(boards_, races, quantum_s: float) -> dict[str, float]:
    """Every step of the headline figures against the step the physics predicts: the reflex
    run's release moves with its comparator trip (the motion after it is the same), by no
    more than the trip moved where the brain opened first; the brain run's release moves
    with the firmware's threshold crossing, give or take ``quantum_s`` (its loop tick and
    PWM phase); the motion speed-up moves only as those releases do. Returns the largest
    steps seen."""
    largest = {"reflex_release_s": 0.0, "brain_release_s": 0.0, "speedup_motion": 0.0}
    for (b0, b1), (d0, d1) in zip(zip(boards_, boards_[1:], strict=False),
                                  zip(races, races[1:], strict=False), strict=True):
        r0, r1, g0, g1 = d0["reflex"], d1["reflex"], d0["brain"], d1["brain"]
        t_trip = [ReflexBoard(b).t_trip_c for b in (b0, b1)]
        fw = [firmware_trip_temp_c(b) for b in (b0, b1)]
        dt_reflex = _crossing_s(b1, t_trip[1]) - _crossing_s(b0, t_trip[0])
        dt_brain = _crossing_s(b1, fw[1]) - _crossing_s(b0, fw[0])
        d_rel = r1["release_s"] - r0["release_s"]
        d_brain = g1["release_s"] - g0["release_s"]
        if r0["first_actor"] == r1["first_actor"] == "reflex":
            assert abs(d_rel - dt_reflex) <= STEP_RTOL * abs(dt_reflex) + STEP_ATOL_S
        elif r0["first_actor"] == r1["first_actor"] == "brain" and r0["override_s"] is None \
                and r1["override_s"] is None:
            assert abs(d_rel - d_brain) <= STEP_ATOL_S  # the brain alone released both
        else:  # the cross-over: the release lies between the two paths' shifts
            assert abs(d_rel) <= max(abs(dt_reflex), abs(dt_brain)) * (1 + STEP_RTOL) \
                + quantum_s
        assert abs(d_brain - dt_brain) <= STEP_RTOL * abs(dt_brain) + quantum_s
        motion_b = g0["release_s"] - g0["drive_s"]
        s_max = max(d0["speedup_motion"], d1["speedup_motion"])
        bound = s_max**2 / motion_b * (abs(d_rel) + abs(r1["drive_s"] - r0["drive_s"])) \
            + s_max * quantum_s / motion_b
        assert abs(d1["speedup_motion"] - d0["speedup_motion"]) <= bound * (1 + STEP_RTOL)
        largest["reflex_release_s"] = max(largest["reflex_release_s"], abs(d_rel))
        largest["brain_release_s"] = max(largest["brain_release_s"], abs(d_brain))
        largest["speedup_motion"] = max(largest["speedup_motion"],
                                        abs(d1["speedup_motion"] - d0["speedup_motion"]))
    return largest


def _no_holes(races) -> None:
    for d in races:
        for path in ("reflex", "brain"):
            assert d[path]["outcome"] == "released", d[path]["reason"]
        assert d["speedup_motion"] is not None and d["speedup_total"] is not None


def test_headline_figures_vary_continuously_with_the_potentiometer(board):
    """pot_ratio 0.55-0.75 in steps of 0.001: no holes, and every step as the physics says."""
    values = [round(0.55 + 0.001 * i, 6) for i in range(201)]
    bs = [with_value(board, "comparator.pot_ratio", v) for v in values]
    races = _series(board, "comparator.pot_ratio", values)
    _no_holes(races)
    b = board.brain
    largest = _check_steps(bs, races, b.sample_period_s + 1.0 / b.pwm_hz)
    assert largest["brain_release_s"] == 0.0  # the brain does not see the potentiometer
    # The speed-up crosses over from the reflex's ~2.1x to 1.0x (brain first).
    speedups = [d["speedup_motion"] for d in races]
    assert max(speedups) > 2.0 and min(speedups) == pytest.approx(1.0)
    print("largest steps (pot_ratio sweep):", largest)


def test_headline_figures_vary_continuously_with_the_object_temperature(board):
    """Object 41-150 °C in steps of 0.5 K: no holes, and every step as the physics says."""
    values = [41.0 + 0.5 * i for i in range(219)]
    bs = [with_value(board, "scenario.object_temp_c", v) for v in values]
    races = _series(board, "scenario.object_temp_c", values)
    _no_holes(races)
    b = board.brain
    largest = _check_steps(bs, races, b.sample_period_s + 1.0 / b.pwm_hz)
    print("largest steps (object temperature sweep):", largest)
