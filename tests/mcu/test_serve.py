"""ADC samples served from C (serve mode of the shim, :mod:`reflexsim.mcu.schedule`)."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks.thermistor import divider_voltage_v
from reflexsim.engine import Simulator, run
from reflexsim.mcu.cosim import FirmwareBrain
from reflexsim.mcu.schedule import (
    GRID_POINTS,
    REFINE_LEVELS,
    REFINE_POINTS,
    adc_schedule,
    sample_millivolts,
)
from reflexsim.mcu.simavr import Mcu, datasheet_code, simavr_millivolts
from reflexsim.params import BoardParams

ADCL, ADCH = 0x78, 0x79  # ATmega328P ADC data registers
F_CPU = 16_000_000
#: After a start (first conversion 25 ADC clocks = 200 µs, then 1 ms loop), a few periods.
SETTLE_S = 0.05
#: Samples the shim may leave to the host in a 0.9 s co-simulation: those within a few
#: cycles of an ADC code change, right after an output edge of the same run, and the one at
#: which the sketch first selects AVCC as its reference.
MAX_HOST_SERVED = 20
#: Bead temperatures at served samples come from the engine's one-time evaluation, those the
#: host serves from its array path; both evaluate one exponential (a few ulps apart).
TEMP_RTOL = 1e-12


def _adc_data(m: Mcu) -> int:
    return m.read_io(ADCL) | (m.read_io(ADCH) << 8)


def test_shim_serves_from_the_schedule(firmware):
    m = Mcu(firmware.elf)
    m.serve_samples(0)
    mv = simavr_millivolts(2.5, 5000)
    m.load_schedule([0], [10**9], [mv], refs=1)  # the sketch selects AVCC (REFS = 01)
    m.set_schedule_end(10**9)
    m.set_stops(pin=False)
    m.run_mask(m.cycles(SETTLE_S))
    assert len(m.sample_log) > 10
    assert all(s.served and s.mv == mv and s.channel == 0 for s in m.sample_log[1:])
    assert _adc_data(m) == datasheet_code(2.5, 5.0)


def test_shim_stops_at_samples_it_cannot_serve(firmware):
    m = Mcu(firmware.elf)
    m.serve_samples(0)
    m.load_schedule([0], [10**9], [simavr_millivolts(1.0, 5000)], refs=1)
    end = m.cycles(0.02)
    m.set_schedule_end(end)
    while True:  # run on until the first sample at or past the end
        m.run_mask(m.cycles(SETTLE_S))
        if m.sample_log and not m.sample_log[-1].served and m.sample_log[-1].cycle >= end:
            break
        assert m.t_s < SETTLE_S, "the shim never handed a sample back"
    first = m.sample_log[-1]
    assert m.cycle >= first.cycle and m.cycle - first.cycle <= 5  # stopped right there
    assert all(s.served for s in m.sample_log[1:-1] if s.cycle < end)


@pytest.fixture(scope="module")
def both_ways(firmware):
    p = BoardParams()
    p = replace(p, hbridge=replace(p.hbridge, override_enabled=False),
                scenario=replace(p.scenario, duration_s=0.9))
    out = {}
    for serve in (True, False):
        sim = Simulator(p, record=False)
        brain = FirmwareBrain(firmware.elf, p, serve_in_c=serve)
        out[serve] = run(sim, brain, p.scenario.duration_s), brain
    return out


def test_served_run_equals_the_host_served_run(both_ways):
    (res_c, c), (res_py, py) = both_ways[True], both_ways[False]
    assert c.adc_log == py.adc_log
    assert c.pin_log == py.pin_log
    assert c.lines == py.lines
    assert [(e.t_s, e.source, e.kind) for e in res_c.events] \
        == [(e.t_s, e.source, e.kind) for e in res_py.events]
    for a, b in zip(res_c.events, res_py.events, strict=True):
        assert a.data.keys() == b.data.keys()
        for key, value in a.data.items():
            if key == "temp_bead_c":  # the engine's one-time and array paths of exp()
                assert value == pytest.approx(b.data[key], rel=TEMP_RTOL)
            else:
                assert value == b.data[key], key
    # A busy firmware: it detected, opened with PWM on D6 and logged over the UART.
    assert res_c.events.has("brain.release_cmd")
    assert sum(ch.pin == "D6" and not ch.external for ch in c.pin_log) > 100


def test_most_samples_never_stop_the_mcu(both_ways):
    _, c = both_ways[True]
    assert len(c.adc_log) - c.samples_served_in_c <= MAX_HOST_SERVED
    assert c.samples_served_in_c > 500  # 1 ms sampling over 0.9 s
    assert c.schedules_built <= 10  # rebuilt only when the bead's trajectory changes


def _exp_sim(t0_c: float, tinf_c: float, tau_s: float):
    """A stand-in for the simulator: one first-order bead trajectory and the real divider."""
    p = BoardParams()

    def predict_temp_c(t):
        t = np.asarray(t, dtype=float)
        return tinf_c + (t0_c - tinf_c) * np.exp(-t / tau_s)

    board = SimpleNamespace(divider_v=lambda temp: divider_voltage_v(
        temp, p.supply.logic_v, p.comparator.bias_current_a, p.thermistor))
    return SimpleNamespace(predict_temp_c=predict_temp_c, board=board)


@settings(max_examples=25, deadline=None, derandomize=True, database=None)
@given(t0=st.floats(-20.0, 120.0), tinf=st.floats(-20.0, 120.0),
       tau=st.floats(0.01, 30.0), span_s=st.floats(1e-3, 2.0), vref_mv=st.sampled_from(
           [5000, 4500, 3300]), seed=st.integers(0, 2**32 - 1))
def test_schedule_values_are_the_exact_sample_values(t0, tinf, tau, span_s, vref_mv, seed):
    sim = _exp_sim(t0, tinf, tau)
    c0, c1 = 1000, 1000 + int(span_s * F_CPU)
    lo, hi, mv = adc_schedule(sim, c0, c1, F_CPU, vref_mv)
    assert np.all(lo <= hi) and np.all(hi[:-1] < lo[1:])
    rng = np.random.default_rng(seed)
    cycles = np.sort(rng.integers(c0, c1 + 1, size=2000))
    k = np.searchsorted(hi, cycles)
    inside = (k < hi.size) & (lo[np.minimum(k, hi.size - 1)] <= cycles)
    exact = sample_millivolts(sim, cycles, F_CPU, vref_mv)
    assert np.array_equal(mv[k[inside]], exact[inside])
    # One by one, as the host serves a sample (the simulator's value, then the conversion).
    for c in cycles[inside][:50]:
        v = float(sim.board.divider_v(float(sim.predict_temp_c([c / F_CPU])[0])))
        assert mv[np.searchsorted(hi, c)] == simavr_millivolts(v, vref_mv)
    # Left to the host: the cycles around each code change, the first grid's spacing
    # divided by 16 at each refinement level (+ integer rounding).
    gaps = lo[1:] - hi[:-1] - 1
    per_change = (c1 - c0) / (GRID_POINTS - 1) / (REFINE_POINTS + 1) ** REFINE_LEVELS + 2
    assert np.all(gaps <= math.ceil(per_change))


def test_no_schedule_for_a_trajectory_that_turns():
    p = BoardParams()
    sim = SimpleNamespace(
        predict_temp_c=lambda t: 40.0 + 20.0 * np.sin(2 * np.pi * np.asarray(t, float)),
        board=SimpleNamespace(divider_v=lambda temp: divider_voltage_v(
            temp, p.supply.logic_v, p.comparator.bias_current_a, p.thermistor)))
    assert adc_schedule(sim, 0, F_CPU, F_CPU, 5000) is None


@settings(max_examples=3, deadline=None, derandomize=True, database=None)
@given(object_c=st.floats(45.0, 90.0), ambient_c=st.floats(15.0, 32.0),
       contact_s=st.floats(0.05, 0.3), reflex=st.booleans())
def test_served_equals_host_served_away_from_defaults(firmware, object_c, ambient_c,
                                                      contact_s, reflex):
    # The scenario, not the firmware's figures (the ELF is built for the defaults).
    p = BoardParams()
    p = replace(p, scenario=replace(p.scenario, object_temp_c=object_c, ambient_c=ambient_c,
                                    contact_s=contact_s, duration_s=1.0),
                hbridge=replace(p.hbridge, override_enabled=reflex))
    logs = []
    for serve in (True, False):
        brain = FirmwareBrain(firmware.elf, p, serve_in_c=serve)
        res = run(Simulator(p, record=False), brain, p.scenario.duration_s)
        logs.append((brain.adc_log, brain.pin_log, brain.lines,
                     [(e.t_s, e.kind) for e in res.events]))
    assert logs[0] == logs[1]
