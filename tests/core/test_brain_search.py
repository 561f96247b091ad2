"""The brain's tick search: the one-call scan of short stretches and the bisection of long
ones find the same ticks, over the parameter space the firmware is tuned in."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from reflexsim import brain
from reflexsim.params import BoardParams, with_value
from reflexsim.simulation import simulate

from ..boards import board_or_reject


def _events(p: BoardParams) -> list[tuple[float, str]]:
    res = simulate(p, record=False, until="duration")
    return [(e.t_s, e.kind) for e in res.events]


@st.composite
def boards(draw):
    threshold = draw(st.floats(30.0, 55.0))
    values = {
        "brain.threshold_c": threshold,
        "brain.hysteresis_c": draw(st.floats(0.5, 5.0)),
        "brain.averaging": draw(st.integers(1, 16)),
        "comparator.pot_ratio": draw(st.floats(0.55, 0.75)),
        # Hot enough, long enough for the brain to decide (bead τ ≈ 1 s in contact).
        "scenario.object_temp_c": threshold + draw(st.floats(20.0, 40.0)),
        "scenario.duration_s": draw(st.floats(2.0, 3.0)),
        "hbridge.override_enabled": draw(st.booleans()),
    }
    p = board_or_reject(values)
    return p


@given(boards())
@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
def test_scan_and_bisection_find_the_same_ticks(monkeypatch, p):
    monkeypatch.setattr(brain, "DIRECT_TICKS", 10**9)  # always scan
    scanned = _events(p)
    monkeypatch.setattr(brain, "DIRECT_TICKS", 0)  # always bisect
    bisected = _events(p)
    assert scanned == bisected
    # Without the override nothing releases the object before the brain decides (with it,
    # a reflex that trips early may release it before the bead reaches the brain's threshold).
    if not p.hbridge.override_enabled:
        assert any(kind == "brain.detect" for _, kind in scanned)


def test_default_race_exercises_both_searches(monkeypatch):
    """At the defaults both branches run: the quiet hold before contact is one long stretch
    (bisected), the PWM edges while opening come a tick apart (scanned)."""
    seen = {"scan": 0, "bisect": 0}
    scan, bisect = brain.BehaviouralBrain._scan, brain.BehaviouralBrain._first_tick

    def counting_scan(self, codes):
        seen["scan"] += 1
        return scan(self, codes)

    def counting_bisect(self, sim, k0, k1):
        seen["bisect"] += 1
        return bisect(self, sim, k0, k1)

    monkeypatch.setattr(brain.BehaviouralBrain, "_scan", counting_scan)
    monkeypatch.setattr(brain.BehaviouralBrain, "_first_tick", counting_bisect)
    ev = _events(BoardParams())
    assert seen["scan"] > 0 and seen["bisect"] > 0
    assert [k for _, k in ev].count("brain.detect") == 1


@pytest.mark.parametrize("averaging", [1, 4, 16])
def test_detect_tick_independent_of_the_search(monkeypatch, averaging):
    p = with_value(BoardParams(), "brain.averaging", averaging)
    monkeypatch.setattr(brain, "DIRECT_TICKS", 10**9)
    a = [t for t, k in _events(p) if k == "brain.detect"]
    monkeypatch.setattr(brain, "DIRECT_TICKS", 0)
    b = [t for t, k in _events(p) if k == "brain.detect"]
    assert a == b and len(a) == 1


def test_window_spanning_the_end_of_contact_is_not_bisected_blindly(monkeypatch):
    """The bead peaks when the reflex releases the object; the average of the next ticks
    mixes codes from before and after the peak, so it is not monotone over a long quiet
    stretch. The brain decides on the first tick whose average reaches the hot code, found
    here tick by tick from the recorded divider (independent of the search), whichever
    search runs. (Before issue 11 the bisection missed this tick.)"""
    p = BoardParams()
    for k, v in {"brain.threshold_c": 40.125, "brain.averaging": 2,
                 "comparator.pot_ratio": 0.651, "scenario.object_temp_c": 60.125,
                 "scenario.duration_s": 2.0}.items():
        p = with_value(p, k, v)
    b = p.brain
    res = simulate(p, until="duration")
    tr = res.trace
    t_sensed = res.events.first("brain.reflex_sensed").t_s
    # the loop's tick k is at boot_s + k sample_period_s
    ks = np.arange(int((t_sensed - b.boot_s) / b.sample_period_s) + 1, 1000)
    v = np.interp(b.boot_s + ks * b.sample_period_s + b.sh_delay_s, tr.t_s, tr["v_div"])
    codes = brain.adc_code(v, p.supply.logic_v).astype(int)
    sums = codes[1:] + codes[:-1]
    first = int(ks[1:][np.argmax(sums >= brain.firmware_constants(p)["sum_hot_on"])])
    expected = b.boot_s + first * b.sample_period_s + b.conversion_s + b.processing_s
    for direct in (0, brain.DIRECT_TICKS):
        monkeypatch.setattr(brain, "DIRECT_TICKS", direct)
        got = simulate(p, record=False, until="duration").events.first("brain.detect")
        assert got is not None and got.t_s == pytest.approx(expected, abs=1e-12)


@given(st.one_of(st.floats(allow_nan=False), st.floats(-1.0, 6.0),
                 st.integers(-2, 1100).map(lambda c: c * 5.0 / brain.ADC_COUNTS)),
       st.sampled_from([5.0, 3.3, 1.1]))
@settings(max_examples=300, deadline=None)
def test_one_code_in_plain_floats_is_the_array_code(v, ref_v):
    """adc_code1 (the brain's per-tick path) gives the array form's code for every input,
    the exact code boundaries, the rails and infinities included."""
    with np.errstate(over="ignore"):  # v * 1024 of a huge v is inf, in both forms
        expected = int(brain.adc_code(np.array([v]), ref_v)[0])
    assert brain.adc_code1(v, ref_v) == expected


def test_one_code_of_nan_is_refused():
    with pytest.raises(ValueError, match="not a number"):
        brain.adc_code1(float("nan"), 5.0)


@given(st.floats(0.0, 1.5), st.floats(0.0, 0.3), st.floats(30.0, 150.0),
       st.floats(1e3, 1e5), st.floats(3000.0, 4500.0), st.sampled_from(["beta", "steinhart-hart"]))
@settings(max_examples=40, deadline=None)
def test_divider_at_one_instant_is_the_predicted_divider(t_run, dt, object_c, r25, beta,
                                                         model):
    """Simulator.divider_v_at (single-time closed form) and predict_divider_v (arrays) agree
    to a few ulps anywhere on the bead's trajectory, in contact or not, whatever the object
    and the thermistor."""
    from reflexsim.board import paper_board
    from reflexsim.engine import Simulator

    p = BoardParams()
    for k, v in {"scenario.object_temp_c": object_c, "thermistor.r25_ohm": r25,
                 "thermistor.beta_k": beta, "thermistor.model": model}.items():
        p = with_value(p, k, v)
    sim = Simulator(paper_board(p), record=False)
    sim.advance_to(t_run)  # through the contact at 0.2 s, or not
    assume(sim.next_internal_event_s(t_run + dt) > t_run + dt)  # the same stretch
    t = t_run + dt
    one, many = sim.divider_v_at(t), float(sim.predict_divider_v([t])[0])
    assert one == pytest.approx(many, rel=4 * np.finfo(float).eps)
