"""Algorithm 1: equations (1)-(4), the empty Q table, the data set, a short deterministic run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reflexsim.learn.classifier import FitReport, TrainingImage
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.loop import (
    Learner,
    LoopParams,
    QTable,
    epsilon,
    epsilon_greedy,
    optimal_actions,
    predicted_reward,
    run_learning,
)
from reflexsim.learn.pain import PainSensor
from reflexsim.learn.scenes import generate_scene
from reflexsim.params import BoardParams, with_value
from reflexsim.validation import ParameterError

KNOWN = QTable(-2.0, 1.0)


def test_predicted_reward_eq1():
    p = [0.0, 0.5, 0.9]
    assert predicted_reward([1, 1, 0], p, KNOWN) == pytest.approx(1.0 + (0.5 * -2 + 0.5 * 1))
    assert predicted_reward([0, 0, 0], p, KNOWN) == 0.0


def test_optimal_actions_eq2_threshold_one_third():
    # pick iff p q_hot + (1 - p) q_cold >= 0, i.e. p <= 1/3 for (-2, 1); ties pick
    assert list(optimal_actions([0.0, 0.3, 1 / 3, 0.34, 1.0], KNOWN)) == [1, 1, 1, 0, 0]


def test_empty_q_table_counts_as_zero_and_ties_pick():
    empty = QTable()
    assert (empty.hot(), empty.cold()) == (0.0, 0.0)
    assert list(optimal_actions([0.0, 0.9], empty)) == [1, 1]
    only_hot = QTable(pick_hot=-2.0)
    assert list(optimal_actions([0.0, 0.2], only_hot)) == [1, 0]
    assert predicted_reward([1, 1], [0.0, 0.9], empty) == 0.0


def test_epsilon_eq4():
    assert epsilon(0, 0.3) == 1.0
    assert epsilon(5, 0.3) == pytest.approx(math.exp(-1.5))


def test_epsilon_greedy_eq3():
    rng = np.random.default_rng(0)
    a_opt = np.ones(20000, dtype=int)
    assert np.array_equal(epsilon_greedy(a_opt, 0.0, rng), a_opt)
    # eps = 1: random pick/leave with equal chance (4.5 sd of a binomial mean at n = 20000)
    assert np.mean(epsilon_greedy(a_opt, 1.0, rng)) == pytest.approx(0.5, abs=0.016)
    # eps = 0.4: 0.6 + 0.4 * 0.5 of the optimal picks stay
    assert np.mean(epsilon_greedy(a_opt, 0.4, rng)) == pytest.approx(0.8, abs=0.013)


class _Recorder:
    """A stand-in detector recording what it is trained on (unit test of the learner)."""

    def __init__(self):
        self.trained = False
        self.fits = []

    def detect(self, images):
        return [[] for _ in images]

    def fit(self, dataset, *, seed):
        self.fits.append((list(dataset), seed))
        self.trained = True
        return FitReport(0.1, 0.2, 1, 1, 1, 1)

    def state(self):
        return None

    def load_state(self, state):
        pass


def test_learning_step_pain_fills_q_and_grows_dataset():
    det = _Recorder()
    learner = Learner(det, LoopParams(negatives="all", keep="pain"), seed=0)
    img = generate_scene(2).image
    seen = learner.perceive(img)
    assert np.all(seen.p == 0.0)  # untrained: every object p = 0
    assert learner.learn(img, seen, {0: False}) is None  # no pain: no training (l. 27)
    assert learner.dataset == [] and learner.n == 0
    learner.feel(True)
    learner.feel(False)
    assert learner.q == QTable(-2.0, 1.0)
    report = learner.learn(img, seen, {0: True, 1: False})
    assert report is not None and learner.n == 1
    data, _ = det.fits[0]
    assert len(data) == 14
    assert sum(t.split == "train" for t in data) == 10
    assert all(isinstance(t, TrainingImage) and len(t.hot) == 1 for t in data)
    # "all": every object not in l_hot is a negative of its image
    assert all(len(t.cold) == len(seen.markers) - 1 for t in data)
    learner.learn(img, seen, {0: True})
    assert len(det.fits[1][0]) == 28  # the expanding data set


def test_painless_picks_are_kept_but_do_not_train():
    det = _Recorder()
    learner = Learner(det, LoopParams(), seed=0)  # negatives="picked", keep="picked"
    img = generate_scene(2).image
    seen = learner.perceive(img)
    assert learner.learn(img, seen, {0: False, 2: False}) is None
    assert det.fits == [] and learner.n == 0  # no pain: no training (l. 27)
    assert len(learner.dataset) == 14
    assert all(t.hot == () and len(t.cold) == 2 for t in learner.dataset)
    assert learner.learn(img, seen, {}) is None and len(learner.dataset) == 14  # nothing picked
    learner.learn(img, seen, {1: True})
    assert len(det.fits) == 1 and len(det.fits[0][0]) == 28 and learner.n == 1


def test_unbelieved_negatives_skip_objects_left_as_hot():
    learner = Learner(_Recorder(), LoopParams(negatives="unbelieved", keep="pain"), seed=0)
    img = generate_scene(2).image
    seen = learner.perceive(img)
    learner.q = KNOWN
    seen.p[2] = 0.9  # believed hot and left alone
    learner.learn(img, seen, {0: True})
    assert all(len(t.cold) == len(seen.markers) - 2 for t in learner.detector.fits[0][0])


def test_picked_negatives_only_touch_picked_objects():
    det = _Recorder()
    learner = Learner(det, LoopParams(negatives="picked"), seed=0)
    img = generate_scene(2).image
    seen = learner.perceive(img)
    assert len(seen.markers) >= 3
    learner.learn(img, seen, {0: True, 1: False})
    assert all(len(t.cold) == 1 for t in det.fits[0][0])


def test_bad_split_is_rejected():
    with pytest.raises(ParameterError, match="train_images"):
        LoopParams(images_per_scene=14, train_images=14)


def test_short_run_is_deterministic_and_consistent():
    a = run_learning(3, LoopParams(configs=8))
    b = run_learning(3, LoopParams(configs=8))
    assert a.to_json() == b.to_json()
    doc = a.to_json()
    assert set(doc) == {"configs", "latter_half_perfect", "hot_picks_total"}
    assert set(doc["configs"][0]) == {"epsilon", "trained", "error_opt", "error_applied", "R",
                                      "hot_picked"}
    n = 0
    for r in a.records:
        assert r.epsilon == pytest.approx(math.exp(-0.3 * n))
        n += r.trained
        assert r.iteration == n
        assert r.trained == (r.hot_picked > 0)  # training happens iff a pick hurt
        assert r.error_opt == pytest.approx(abs(r.R - r.r_pred_opt))
    assert a.hot_picks_total == sum(r.hot_picked for r in a.records)
    assert len(a.snapshots) == n


def test_learner_sees_only_pain():
    # A board whose reflex never fires: no pain, so no training and no hot belief, whatever
    # the scenes' ground truth says.
    numb = PainSensor(with_value(BoardParams(), "comparator.pot_ratio", 0.98))
    run = run_learning(1, LoopParams(configs=5), pain=numb)
    assert not any(r.trained for r in run.records)
    assert all(r.epsilon == 1.0 for r in run.records)
    assert run.hot_picks_total == 0


def test_detects_before_training_nothing():
    det = _Recorder()
    img = generate_scene(5).image
    assert det.detect([img]) == [[]]
    assert len(detect_markers(img)) > 0
