"""The cheap coupling path: sample-instant stops, C-fed replay, simavr's INT0 level poll."""

from __future__ import annotations

from dataclasses import replace

import pytest

from reflexsim.mcu.cosim import PIN_MAP, replay_free_running, simulate_cosim
from reflexsim.mcu.simavr import Mcu
from reflexsim.params import BoardParams

#: Arduino's ADC clock is F_CPU/128; the sample-and-hold comes 1.5 ADC clocks after the start.
SAMPLE_DELAY_CYCLES = 192
#: An instruction (and so a stop) can overshoot the requested cycle by its length.
MAX_INSTRUCTION_CYCLES = 5


def test_stop_at_sample_and_hold_instant(mcu):
    mcu.run_until(0.05, stop_on_adc=True)
    start = mcu.adc_starts[-1].cycle
    n = mcu.samples
    r = mcu.run_until(0.05, stop_on_sample=True)
    assert r.sample and mcu.samples == n + 1
    assert start + SAMPLE_DELAY_CYCLES <= mcu.cycle \
        <= start + SAMPLE_DELAY_CYCLES + MAX_INSTRUCTION_CYCLES


@pytest.mark.parametrize("strict", [False, True], ids=["default", "strict"])
def test_level_int_quirk_polls_every_cycle_while_low(firmware, strict):
    # simavr 1.6 starts a per-cycle poll when INT0's pin goes low in level mode (ISC0 = 00,
    # the reset value); the firmware switches INT0 to RISING only after its banner.
    m = Mcu(firmware.elf, strict_level_int=strict)
    m.run(100)
    before = m.cycle_timer_count
    m.set_pin("D2", 0)
    m.run(m.cycle + 1000)
    assert m.cycle_timer_count - before == (1 if strict else 0)


@pytest.fixture(scope="module")
def short_cosim(firmware):
    p = BoardParams()
    p = replace(p, hbridge=replace(p.hbridge, override_enabled=False),
                scenario=replace(p.scenario, duration_s=0.9))
    _, brain = simulate_cosim(p, elf=firmware.elf, record=False)
    return p, brain


def test_replay_reproduces_the_cosimulation(firmware, short_cosim):
    p, brain = short_cosim
    m = replay_free_running(firmware.elf, brain, p.scenario.duration_s, p.supply.logic_v)
    assert m.replay_left == 0
    outputs = [c for c in brain.pin_log if c.pin in PIN_MAP]
    assert sum(c.pin == "D6" for c in outputs) > 100  # the PWM ran: a hot, busy firmware
    assert m.pin_changes == brain.pin_log
    text = "".join(line + "\n" for _, line in brain.lines)
    assert m.take_uart_text().replace("\r", "").startswith(text)
    assert m.samples == len(brain.adc_log)
