"""Two boards tuned to different trip temperatures learn different hot sets (issue 15)."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.learn.classifier import ThinDetector
from reflexsim.learn.evaluate import agreement, held_out_scenes, learned_boundary_c
from reflexsim.learn.loop import LoopParams, run_learning
from reflexsim.learn.pain import PainSensor
from reflexsim.params import BoardParams, with_value
from reflexsim.tuning import tune

TRIPS_C = (40.0, 60.0)
#: The issue's figure: each classifier agrees with its own board on this share of held-out
#: grasps.
MIN_AGREEMENT = 0.9
#: Of the held-out grasps between the two boards' boundaries, the classifiers disagree on at
#: least this share (measured 0.88 on seed 12: the misses sit within 1-2 K of a boundary).
MIN_DISAGREEMENT_BETWEEN = 0.8
#: The issue's figure for the learned boundary against the board's simulated trip temperature
#: at the grasp duration (measured +4.0 K and +0.1 K on seed 12).
BOUNDARY_GOAL_K = 5.0
SEED = 12
HELD_OUT = 40


@pytest.fixture(scope="module")
def learned():
    out = {}
    for trip in TRIPS_C:
        ratio = tune(BoardParams(), trip_temp_c=trip, simulate_ramp=False).pot_ratio
        sensor = PainSensor(with_value(BoardParams(), "comparator.pot_ratio", ratio))
        det = ThinDetector(seed=SEED)
        run_learning(SEED, LoopParams(), detector=det, pain=sensor)
        out[trip] = (sensor, det)
    return out


def test_each_classifier_agrees_with_its_own_board(learned):
    scenes = held_out_scenes(HELD_OUT)
    for trip, (sensor, det) in learned.items():
        share, n, *_ = agreement(det, sensor, scenes)
        assert n > 100
        assert share >= MIN_AGREEMENT, (trip, share)


def test_the_two_disagree_between_the_thresholds(learned):
    scenes = held_out_scenes(HELD_OUT)
    (s40, d40), (s60, d60) = learned[40.0], learned[60.0]
    lo, hi = s40.boundary_c(), s60.boundary_c()
    assert hi - lo > 15.0  # the boards differ (thermal lag raises both above the trip)
    _, _, temps, says40, hurts40 = agreement(d40, s40, scenes)
    _, _, temps60, says60, hurts60 = agreement(d60, s60, scenes)
    assert np.array_equal(temps, temps60)
    between = (temps >= lo) & (temps < hi)
    assert between.sum() >= 10
    assert np.all(hurts40[between]) and not np.any(hurts60[between])  # the boards' truth
    disagree = says40 != says60
    assert disagree[between].mean() >= MIN_DISAGREEMENT_BETWEEN
    assert disagree[~between].mean() < disagree[between].mean()


def test_each_learned_boundary_is_its_boards(learned):
    probes = held_out_scenes(6, 1000)
    for trip, (sensor, det) in learned.items():
        edge = learned_boundary_c(det, probes)
        assert edge == pytest.approx(sensor.boundary_c(), abs=BOUNDARY_GOAL_K), trip
