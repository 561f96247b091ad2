"""Uncertainty-directed exploration (eq. 3 with the paper's Sec. VI suggestion)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn.loop import (
    UNCERTAINTY_FLOOR,
    Learner,
    LoopParams,
    Perception,
    QTable,
    decision_threshold,
    directed_epsilon_greedy,
    epsilon_greedy,
    run_learning,
    uncertainty_weights,
)
from reflexsim.validation import ParameterError

#: Draws of the frequency checks; their binomial standard error at p = 0.5 is 0.5/sqrt(N).
DRAWS = 20000
#: Five standard errors of a share estimated from DRAWS draws.
FREQ_TOL = 5 * 0.5 / DRAWS ** 0.5


def test_threshold_is_where_eq2_flips():
    assert decision_threshold(QTable()) is None
    assert decision_threshold(QTable(-2.0, None)) is None
    assert decision_threshold(QTable(-2.0, 1.0)) == pytest.approx(1.0 / 3.0)
    # p* q_hot + (1 - p*) q_cold = 0 for any pair of rewards
    for q_hot, q_cold in ((-1.0, 1.0), (-5.0, 0.5), (-0.2, 3.0)):
        t = decision_threshold(QTable(q_hot, q_cold))
        assert t * q_hot + (1.0 - t) * q_cold == pytest.approx(0.0, abs=1e-12)


@given(t=st.floats(0.01, 0.99), p=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20))
def test_weights_peak_at_the_threshold_and_keep_a_floor(t, p):
    w = uncertainty_weights(p, t)
    assert np.all((w >= UNCERTAINTY_FLOOR) & (w <= 1.0))
    assert uncertainty_weights([t], t)[0] == pytest.approx(1.0)
    # nearer the threshold never weighs less
    d = np.abs(np.asarray(p) - t)
    order = np.argsort(d, kind="stable")
    assert np.all(np.diff(w[order]) <= 1e-12)
    assert np.all(uncertainty_weights(p, None) == 1.0)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), eps=st.floats(0.0, 1.0),
       p=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8))
def test_directed_explores_as_many_objects_as_eq3(seed, eps, p):
    a_opt = (np.asarray(p) < 1.0 / 3.0).astype(int)
    a = directed_epsilon_greedy(a_opt, p, eps, 1.0 / 3.0, np.random.default_rng(seed))
    assert a.shape == a_opt.shape and set(a.tolist()) <= {0, 1}
    if eps == 0.0:
        assert np.array_equal(a, a_opt)


def test_directed_exploration_prefers_uncertain_objects():
    rng = np.random.default_rng(5)
    p = np.array([0.02, 0.34, 0.98])  # sure cold, at the threshold, sure hot
    a_opt = np.array([1, 0, 0])
    changed = np.zeros(3)
    for _ in range(DRAWS):
        changed += directed_epsilon_greedy(a_opt, p, 0.3, 1.0 / 3.0, rng) != a_opt
    share = changed / DRAWS
    # weights 0.53, 1 and the floor: the nearer the threshold, the more often explored
    assert share[1] > share[0] + FREQ_TOL and share[0] > share[2] + FREQ_TOL
    # uniform eq. (3) changes each with probability eps / 2 whatever p
    changed[:] = 0
    for _ in range(DRAWS):
        changed += epsilon_greedy(a_opt, 0.3, rng) != a_opt
    assert np.allclose(changed / DRAWS, 0.15, atol=FREQ_TOL)


def test_without_a_threshold_it_is_uniform_over_objects():
    rng = np.random.default_rng(9)
    p = np.array([0.0, 0.5, 1.0])
    explored = np.zeros(3)
    for _ in range(DRAWS):
        explored += directed_epsilon_greedy(np.ones(3, int), p, 0.2, None, rng) == 0
    # each object: explored with probability 0.2, then "leave" with probability 1/2
    assert np.allclose(explored / DRAWS, 0.1, atol=FREQ_TOL)


def test_learner_uses_the_option_and_the_option_is_checked():
    class Untrained:
        trained = False

    params = LoopParams(exploration="uncertainty")
    learner = Learner(Untrained(), params, seed=1)
    learner.q = QTable(-2.0, 1.0)
    seen = Perception((), np.array([0.0, 0.33, 0.9, 0.1]))
    a_opt, a, eps = learner.decide(seen)
    assert np.array_equal(a_opt, [1, 1, 0, 1]) and eps == 1.0 and a.shape == (4,)
    with pytest.raises(ParameterError, match="exploration"):
        LoopParams(exploration="greedy")


def test_uncertainty_run_is_deterministic_and_differs_from_uniform():
    runs = [run_learning(4, LoopParams(configs=6, exploration=e))
            for e in ("uncertainty", "uncertainty", "uniform")]
    assert runs[0].to_json() == runs[1].to_json()
    assert runs[0].to_json() != runs[2].to_json()
