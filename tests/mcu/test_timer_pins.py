"""A pin Timer0's compare output drives is not moved by PORT writes (simavr 1.6 moved it)."""

from __future__ import annotations

from reflexsim.mcu.simavr import Mcu

from .test_user_sketches import elf

#: Timer0 fast PWM at 16 MHz / 64: 256 counts of 64 cycles a period.
PERIOD_CYCLES = 256 * 64
#: analogWrite(D6, 128): OC0A high from BOTTOM for 129 counts.
HIGH_CYCLES = 129 * 64
#: A timer-driven pin change is stamped after the instruction it falls in (at most 4 cycles
#: late) and simavr's cycle timers may round a cycle: the grid's tolerance.
GRID_SLACK_CYCLES = 5
RUN_S = 0.05


def test_port_writes_leave_the_pwm_pin_on_its_timer_grid(fw_cache):
    m = Mcu(elf(fw_cache, "pwm_port_write"))
    m.watch(["D6", "D7"], stop=False)
    m.run_until(RUN_S)
    d7 = [c for c in m.pin_changes if c.pin == "D7"]
    # past setup() and the first period (the pin's own set-up edges)
    d6 = [c for c in m.pin_changes if c.pin == "D6" and c.cycle > 2 * PERIOD_CYCLES]
    assert len(d7) > 100  # the loop wrote PORTD every 0.3 ms
    rises = [c.cycle for c in d6 if c.level == 1]
    falls = [c.cycle for c in d6 if c.level == 0]
    origin = rises[0]
    for cy in rises:
        off = (cy - origin) % PERIOD_CYCLES
        assert min(off, PERIOD_CYCLES - off) <= GRID_SLACK_CYCLES, cy
    for cy in falls:
        off = (cy - origin - HIGH_CYCLES) % PERIOD_CYCLES
        assert min(off, PERIOD_CYCLES - off) <= GRID_SLACK_CYCLES, cy
    # one rise and one fall per period, none missed or added
    periods = (d6[-1].cycle - d6[0].cycle) / PERIOD_CYCLES
    assert abs(len(rises) - periods) <= 1 and abs(len(falls) - periods) <= 1
    assert m.timer_pin_writes_undone > 0  # the writes did reach the pin in simavr
