"""Pain labels from the behavioural engine's event stream."""

from __future__ import annotations

import numpy as np

from reflexsim.engine import simulate
from reflexsim.learn.pain import PAIN_KIND, PainSensor
from reflexsim.learn.scenes import SceneSpec
from reflexsim.params import BoardParams, with_value


def test_scene_temperatures_hurt_iff_hot():
    spec = SceneSpec()
    hot = np.arange(spec.plate_temp_min_c, spec.plate_temp_max_c + 1e-9, spec.temp_step_c)
    sensor = PainSensor()
    assert all(sensor.pain(list(hot)))
    assert not any(sensor.pain([spec.ambient_c, 20.0, 30.0]))


def test_label_is_the_reflex_fired_event():
    board = BoardParams()
    sensor = PainSensor(board)
    for t in (25.0, 70.0):
        events = simulate(with_value(board, "scenario.object_temp_c", t), record=False).events
        res = sensor.picks([t])[0]
        assert res.pain == events.has(PAIN_KIND)
        if res.pain:
            assert res.fired_s == events.first(PAIN_KIND).t_s


def test_batches_are_memoised_by_temperature():
    calls = []

    def counted(board):  # the real engine, counted
        calls.append(board.scenario.object_temp_c)
        return simulate(board, record=False).events

    sensor = PainSensor(events_of=counted)
    assert sensor.pain([60.0, 25.0, 60.0, 25.0]) == [True, False, True, False]
    assert sensor.pain([60.0, 80.0]) == [True, True]
    assert calls == [60.0, 25.0, 80.0] and sensor.runs == 3


def test_board_parameters_decide_the_label():
    # Reference pot near the top: the trip point is far above any object temperature.
    numb = with_value(BoardParams(), "comparator.pot_ratio", 0.98)
    assert PainSensor(numb).pain([90.0]) == [False]
