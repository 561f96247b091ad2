"""The hybrid engine: exact crossings, 555 semantics on the board, PWM, errors, cost."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reflexsim.blocks import comparator as cmp
from reflexsim.blocks import thermal as th
from reflexsim.blocks import thermistor as ntc
from reflexsim.blocks.timer555 import pulse_width_s
from reflexsim.brain import adc_code, firmware_constants
from reflexsim.engine import SimulationError, Simulator, run
from reflexsim.events import EventLog
from reflexsim.simulation import simulate

from .conftest import with_section

#: Edge-time agreement with a closed form (s): the engine root-finds with xtol 1e-15 s.
ATOL_EDGE_S = 1e-9


def test_comparator_trip_time_is_the_closed_form(board):
    res = simulate(board, brain=False, record=False)
    sc, p = board.scenario, board
    v_trip = cmp.trip_threshold_v(p.supply.logic_v, p.comparator)
    ib = p.comparator.bias_current_a
    t_star = float(ntc.divider_temperature_c(v_trip, p.supply.logic_v, ib, p.thermistor))
    t_cross = sc.contact_s + th.crossing_delay_s(sc.ambient_c, sc.object_temp_c,
                                                 p.thermal.tau_contact_s, t_star)
    slope = float(ntc.divider_slope_v_per_k(t_star, p.supply.logic_v, ib, p.thermistor))
    delay = cmp.response_delay_s(slope * (sc.object_temp_c - t_star), p.thermal.tau_contact_s,
                                 p.comparator)
    trip = res.events.first("comparator.trip")
    assert trip.t_s == pytest.approx(t_cross + delay, abs=ATOL_EDGE_S)


def _hot_held_sim(board):
    """A board holding a hot object, no brain: the trigger stays low after the trip."""
    sim = Simulator(board)
    sim.search_horizon_s = 30.0
    return sim


def test_555_stretches_while_triggered_and_refires_on_reset_release(board):
    p = with_section(board, "hbridge", override_enabled=False)  # fingers stay on the object
    sim = _hot_held_sim(p)
    pulse = p.timer555.r_timing_ohm * p.timer555.c_timing_f * math.log(3.0)
    sim.advance_to(0.9)
    fire = sim.events.first("monostable.fire")
    assert fire is not None and fire.data["cause"] == "trigger"
    sim.advance_to(fire.t_s + 3 * pulse)
    assert not sim.events.has("monostable.end")  # set-dominant: trigger held low
    timer = sim.board.part("timer555")
    assert timer.q
    sim.set_pin("reset_n", False)
    sim.advance_to(sim.t_s + 1e-3)
    assert not timer.q
    sim.set_pin("reset_n", True)
    t_release = sim.t_s
    sim.advance_to(sim.t_s + 1e-3)
    refire = sim.events.of_kind("monostable.fire")[-1]
    assert refire.data["cause"] == "reset_release" and refire.t_s == t_release


def test_555_pulse_on_the_board_is_ln3_rc_when_the_trigger_releases_early(board):
    # The reflex releases the object, then the bead cools fast in air (short tau_air) and
    # the comparator lets the trigger go well before the 0.24 s pulse ends: the pulse must
    # end on the threshold, ln 3 · R · C after it fired from a discharged capacitor.
    p = with_section(board, "thermal", tau_air_s=0.02)
    res = simulate(p, brain=False, record=False)
    ev = res.events
    fire, end = ev.first("monostable.fire"), ev.first("monostable.end")
    rel = ev.first("comparator.release")
    assert fire is not None and rel is not None and end is not None
    assert rel.t_s < end.t_s  # the trigger released first; the threshold ended the pulse
    assert end.data["cause"] == "threshold"
    t5 = p.timer555
    # Held discharged, the capacitor sits at the R / R_dis divider (0.75 mV), not at 0 V:
    # the pulse is ln((Vcc − v0)/(Vcc/3))·RC, 33 µs shorter than ln 3·RC.
    v0 = t5.supply_v * t5.r_discharge_ohm / (t5.r_timing_ohm + t5.r_discharge_ohm)
    assert end.t_s - fire.t_s == pytest.approx(pulse_width_s(t5, v0), abs=ATOL_EDGE_S)
    assert end.t_s - fire.t_s == pytest.approx(math.log(3.0) * t5.r_timing_ohm * t5.c_timing_f,
                                               rel=2e-4)


def test_pwm_edges_are_exact_and_the_duty_is_the_firmwares(board):
    p = with_section(board, "hbridge", override_enabled=False)
    res = simulate(p, record=False)
    states = [e for e in res.events.of_kind("bridge.state")]
    fw = [(e.t_s, f.t_s) for e, f in zip(states, states[1:], strict=False)
          if e.data["state"] == "forward" and f.data["state"] == "brake"]
    period = 1.0 / p.brain.pwm_hz
    k = firmware_constants(p)
    widths = np.array([b - a for a, b in fw[1:-1]])
    np.testing.assert_allclose(widths, k["forward_fraction"] * period, atol=ATOL_EDGE_S)
    starts = np.array([a for a, _ in fw[1:-1]])
    np.testing.assert_allclose(np.diff(starts), period, atol=ATOL_EDGE_S)


def test_brain_detects_on_the_first_tick_whose_average_reaches_the_threshold(board):
    p = with_section(board, "hbridge", override_enabled=False)
    res = simulate(p, record=False)
    b, sc = p.brain, p.scenario
    k = firmware_constants(p)
    # the loop's ticks: boot_s after reset (its setup() done), then every sample period
    ticks = b.boot_s + np.arange(int(sc.duration_s / b.sample_period_s)) * b.sample_period_s
    temps = np.where(ticks + b.sh_delay_s < sc.contact_s, sc.ambient_c,
                     sc.object_temp_c + (sc.ambient_c - sc.object_temp_c)
                     * np.exp(-(ticks + b.sh_delay_s - sc.contact_s) / p.thermal.tau_contact_s))
    v = ntc.divider_voltage_v(temps, p.supply.logic_v, p.comparator.bias_current_a,
                              p.thermistor)
    codes = adc_code(v, p.supply.logic_v)
    sums = np.convolve(codes, np.ones(b.averaging), mode="full")[: codes.size]
    sums[: b.averaging - 1] += codes[0] * np.arange(b.averaging - 1, 0, -1)  # pre-filled
    first = int(np.argmax(sums >= k["sum_hot_on"]))
    expected = ticks[first] + b.conversion_s + b.processing_s
    assert res.events.first("brain.detect").t_s == pytest.approx(expected, abs=ATOL_EDGE_S)


@pytest.mark.parametrize("reflex", [True, False], ids=["reflex", "brain-only"])
def test_object_at_ambient_trips_nothing(board, reflex):
    p = with_section(board, "scenario", object_temp_c=board.scenario.ambient_c,
                     duration_s=5.0)
    p = with_section(p, "hbridge", override_enabled=reflex)
    ev = simulate(p, record=False).events
    for kind in ("comparator.trip", "monostable.fire", "brain.detect", "release.clear",
                 "reflex.fired"):
        assert not ev.has(kind), kind


def test_cost_grows_with_events_not_simulated_time(board):
    short = with_section(board, "scenario", object_temp_c=25.0, duration_s=2.0)
    long = with_section(board, "scenario", object_temp_c=25.0, duration_s=20.0)
    sims = []
    for p in (short, long):
        sim = Simulator(p, record=False)
        from reflexsim.brain import BehaviouralBrain

        brain = BehaviouralBrain(p)
        steps = {"n": 0}
        orig_next = brain.next_action_s

        def counting_next(s, lim, orig_next=orig_next, steps=steps):
            steps["n"] += 1
            return orig_next(s, lim)

        brain.next_action_s = counting_next
        run(sim, brain, p.scenario.duration_s)
        sims.append((sim.n_crossings, steps["n"]))
    # The same events and (batched) controller steps, whether the hold lasts 2 s or 20 s.
    assert sims[0] == sims[1]


def test_non_finite_state_raises_naming_block_and_time(board):
    sim = Simulator(board)
    sim.advance_to(0.05)
    with pytest.raises(SimulationError, match=r"motor at t = 0\.05 s"):
        sim.reanchor("motor", np.array([math.nan, 0.0, 0.0]))


def test_same_input_same_output_bit_for_bit(board):
    a, b = simulate(board), simulate(board)
    assert a.events == b.events
    assert np.array_equal(a.trace.t_s, b.trace.t_s)
    assert np.array_equal(a.trace.data, b.trace.data)


def test_event_stream_round_trips_through_json_lines(race):
    ev = race.reflex_run.events
    assert EventLog.from_jsonl(ev.to_jsonl()) == ev


def test_set_pins_drives_several_pins_at_once(board):
    """One write to a port changes the bridge's two inputs in the same instant: through
    set_pins the bridge goes reverse -> forward with no zero-length brake between; pin by pin
    it passes the brake (11) for no time."""
    p = with_section(board, "hbridge", override_enabled=False)

    def states_after_flip(flip) -> list[str]:
        sim = Simulator(p)
        sim.set_pins({"cmd1": False, "cmd2": True})  # reverse
        sim.advance_to(1e-3)
        n = len(sim.events.of_kind("bridge.state"))
        flip(sim)
        sim.advance_to(2e-3)
        return [e.data["state"] for e in sim.events.of_kind("bridge.state")][n - 1:]

    assert states_after_flip(lambda s: s.set_pins({"cmd1": True, "cmd2": False})) == \
        ["reverse", "forward"]
    assert states_after_flip(lambda s: (s.set_pin("cmd1", True), s.set_pin("cmd2", False))) \
        == ["reverse", "brake", "forward"]
    with pytest.raises(KeyError, match="unknown MCU pin 'cmd3'"):
        Simulator(p).set_pins({"cmd1": True, "cmd3": False})
