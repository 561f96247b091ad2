"""Sketches that do unusual things with the pins, the ADC, the timers and the PC
(tests/mcu/data/sketches/), each through the real avr-gcc build, simavr and the board: the
timing its code implies, or one clear line (exit 2), or a warning; every run ends in
bounded time.

The sketches keep the project's pin map (D5/D6 bridge, D7 RESET, A0) and open above ADC code
700, as those of test_user_sketches.py do, whose helpers and bounds these tests share.
"""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.cli import main
from reflexsim.mcu.cosim import simulate_cosim
from reflexsim.mcu.diagnose import adc_warnings, input_warnings
from reflexsim.params import BoardParams
from reflexsim.simulation import simulate

from .test_user_sketches import (
    ADC_CLOCK_S,
    CODE_AFTER_RESULT_S,
    CYCLE_S,
    F_CPU,
    INSN_CYCLES,
    SKETCHES,
    TIMER0_ISR_S,
    elf,
    first_sample_above,
    no_override,
)

#: analogRead's own cost around one conversion (the call, ADMUX, ADSC, the polling and the
#: compare): under 60 cycles.
READ_CODE_S = 60 * CYCLE_S
#: pinMode() or digitalWrite(): the pin lookups and the port write, under 80 cycles.
PIN_CALL_S = 80 * CYCLE_S
#: Times are cycle / F_CPU: equal cycle counts may differ by float rounding, far under a cycle.
ROUND_S = CYCLE_S / 2
#: delay(ms) counts micros(), which steps by 4 µs: the wait is ms to ms + 4 µs.
MICROS_STEP_S = 4e-6


@pytest.fixture(scope="module")
def board() -> BoardParams:
    return BoardParams()


def _changes(trace, name: str) -> list[tuple[float, float]]:
    v = np.asarray(trace[name])
    i = np.nonzero(np.diff(v))[0] + 1
    return [(float(trace.t_s[k]), float(v[k])) for k in i]


def _undriven(brain, pin: str) -> list[tuple[int, int]]:
    """``(cycle, pull-up)`` of each time the firmware made ``pin`` an input again."""
    return [(c.cycle, c.level) for c in brain.pin_log if c.pin == pin and not c.driven]


# ------------------------------------------------------------------ pinMode(INPUT) mid-run
def test_reset_let_go_with_input_pullup_rearms_the_reflex(fw_cache):
    """RESET held low from setup(), then pinMode(D7, INPUT_PULLUP) after delay(100): the
    pin no longer drives the 555's RESET, which takes its undriven level (high) at that
    cycle; the reflex is armed again and trips and releases at the times of the board with
    no brain at all (pins undriven, brake)."""
    p = BoardParams()
    res, brain = simulate_cosim(p, elf=elf(fw_cache, "input_reset"),
                                stop_kinds=("release.clear",))
    (c_in, up0), (c_up, up1) = _undriven(brain, "D7")  # DDR cleared, then the pull-up on
    assert (up0, up1) == (0, 1) and c_up > c_in
    exact = CYCLE_S  # the board applies an MCU edge at its cycle stamp
    (_, v_low), (t_high, v_high) = _changes(res.trace, "reset_n")
    assert (v_low, v_high) == (0.0, 1.0)
    assert t_high == pytest.approx(c_in / F_CPU, abs=exact)
    # delay(100) after the last set-up call: 100 ms to 100 ms + a micros() step and the
    # pinMode, perhaps after a Timer0 interrupt.
    c_setup = max(c.cycle for c in brain.pin_log if c.driven and c.cycle < c_in)
    assert 0.1 <= (c_in - c_setup) * CYCLE_S <= 0.1 + MICROS_STEP_S + 2 * PIN_CALL_S \
        + TIMER0_ISR_S
    assert res.events.first("monostable.reset_release").t_s == pytest.approx(t_high,
                                                                              abs=exact)
    ref = simulate(p, brain=False, record=False)
    for kind in ("reflex.fired", "release.clear"):
        # The same closed-form flows and guards: equal to the solver's own precision.
        assert res.events.first(kind).t_s == pytest.approx(ref.events.first(kind).t_s,
                                                           rel=1e-12, abs=1e-12)
    assert brain.inputs[-2:] == [(c_in / F_CPU, "D7", False), (c_up / F_CPU, "D7", True)]
    assert brain.run_warnings() == []  # the board pulls RESET high: the pull-up agrees


def test_bridge_input_let_go_brakes_and_driving_again_opens(fw_cache, board):
    """IN2 (D6) low to open, pinMode(INPUT) 10 ms later (high-impedance: the board's IN2 is
    high, brake), pinMode(OUTPUT) 10 ms after that (PORT bit cleared by pinMode(INPUT): low,
    open again): the board follows each at its cycle."""
    p = no_override(board)
    res, brain = simulate_cosim(p, elf=elf(fw_cache, "input_bridge"),
                                stop_kinds=("release.clear",))
    [(c_in, pull)] = _undriven(brain, "D6")
    assert pull == 0
    t_open = brain.first_open_cmd_s
    (t0, v0), (t1, v1), (t2, v2) = _changes(res.trace, "cmd2")
    assert (v0, v1, v2) == (0.0, 1.0, 0.0) and t0 == t_open
    assert t1 == pytest.approx(c_in / F_CPU, abs=CYCLE_S)
    after = [c.cycle for c in brain.pin_log if c.pin == "D6" and c.driven and c.cycle > c_in]
    assert t2 == pytest.approx(after[0] / F_CPU, abs=CYCLE_S)
    for a, b in ((t0, t1), (t1, t2)):  # delay(10) and one pinMode
        assert 10e-3 <= b - a <= 10e-3 + MICROS_STEP_S + PIN_CALL_S + TIMER0_ISR_S
    states = [e.data["state"] for e in res.events.of_kind("bridge.state") if e.t_s >= t_open]
    assert states[:3] == ["forward", "brake", "forward"]
    # The VCD's MCU pin reads what a probe on D6 would: the board's level while undriven.
    d6 = [(t, lv) for t, lv in brain.pin_signals(t2)["mcu_cmd2"] if t >= t_open]
    assert d6 == [(t0, 0), (c_in / F_CPU, 1), (after[0] / F_CPU, 0)]
    assert res.events.first("release.clear").t_s > t2  # the brake held it: released later


def test_serve_board_follows_the_reset_pin_let_go(fw_cache):
    """``serve``: the emulated Nano's board sees RESET low until the sketch lets go of D7
    (100 ms), then high."""
    from reflexsim.mcu.serve import SLICE_S, EmulatedNano, Scenario

    n = EmulatedNano(BoardParams(), elf(fw_cache, "input_reset"), Scenario(60.0, 25.0, 0.05))
    seen = []
    while n.t_s < 0.12:
        n.advance(min(n.t_s + SLICE_S, 0.12))
        seen.append((n.t_s, n.sim.pin_level("reset_n")))
    assert all(not lv for t, lv in seen if 1e-3 < t < 0.1)
    assert all(lv for t, lv in seen if t > 0.1 + SLICE_S)
    assert n.brain.inputs and n.new_warnings() == []


def test_race_cli_reflex_released_after_reset_let_go(fw_cache, monkeypatch, capsys):
    import json

    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    assert main(["race", "--engine", "cosim", "--json", "--sketch",
                 str(SKETCHES / "input_reset"), "--set", "scenario.duration_s=1.0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reflex"]["outcome"] == "released"
    assert out["reflex"]["first_actor"] == "reflex"
    assert out["brain"]["outcome"] != "released"  # this brain never opens


def test_pullup_against_a_pull_down_is_told():
    """The divider case (no such input on the paper's board): told, not guessed."""
    inputs = [(0.5, "D7", False), (0.5000003, "D7", True)]
    pins = {"D5": "cmd1", "D6": "cmd2", "D7": "reset_n"}
    assert input_warnings(inputs, pins, {"cmd1": True, "cmd2": True, "reset_n": True}) == []
    [line] = input_warnings(inputs, pins, {"cmd1": True, "cmd2": True, "reset_n": False})
    assert line.startswith("the firmware made D7 (reset_n) an input with its pull-up on "
                           "(INPUT_PULLUP) at t = 0.500000 s")


# ------------------------------------------------------------------ ADC and timers
@pytest.mark.parametrize("name, period_lo_s, period_hi_s, adc_clock_s", [
    # ADCSRA by hand, prescaler 16 (1 MHz ADC clock): 13 clocks a conversion, polled.
    ("adc_prescaler", 13 * 16 * CYCLE_S, 13 * 16 * CYCLE_S + READ_CODE_S + TIMER0_ISR_S,
     16 * CYCLE_S),
    # Free-running (ADATE): a conversion every 13 ADC clocks exactly, whatever loop() does.
    # (simavr starts the next one after the instruction the previous ends in: up to an
    # instruction late each time, where the chip keeps to its ADC clock.)
    ("adc_free_running", 13 * ADC_CLOCK_S, 13 * ADC_CLOCK_S + INSN_CYCLES * CYCLE_S,
     ADC_CLOCK_S),
    # Timer2 CTC at 1 kHz reads in its ISR: 16000 cycles apart, but a Timer0 interrupt
    # running when the compare matches delays that one ISR.
    ("timer2_read", 1e-3 - TIMER0_ISR_S, 1e-3 + TIMER0_ISR_S, ADC_CLOCK_S),
    # Idle sleep, woken by each Timer0 overflow (1024 µs): one reading per overflow, the
    # same wake-up path each time (a few cycles of spread).
    ("sleep_idle", 1.024e-3 - INSN_CYCLES * CYCLE_S, 1.024e-3 + INSN_CYCLES * CYCLE_S,
     ADC_CLOCK_S),
])
def test_reading_period_and_decision_follow_the_code(fw_cache, board, name, period_lo_s,
                                                     period_hi_s, adc_clock_s):
    """The sampling period the code implies, and the opening 11.5 ADC clocks (sample-and-
    hold to result, datasheet 24.4) of *its* prescaler after the first sample above 700,
    plus the code after the result."""
    p = no_override(board)
    res, brain = simulate_cosim(p, elf=elf(fw_cache, name), record=False,
                                stop_kinds=("release.clear",))
    k, samples = first_sample_above(brain, p)
    periods = [b[0] - a[0] for a, b in zip(samples[1:k], samples[2:k + 1], strict=True)]
    assert period_lo_s - ROUND_S <= min(periods), min(periods)
    assert max(periods) <= period_hi_s + ROUND_S, max(periods)
    dt = brain.first_open_cmd_s - samples[k][0]
    sh_to_result = 11.5 * adc_clock_s
    assert sh_to_result <= dt <= sh_to_result + CODE_AFTER_RESULT_S, dt
    assert res.events.has("release.clear")
    assert brain.run_warnings() == []


def test_internal_reference_switched_mid_run_opens_on_the_next_reading(fw_cache, board):
    """AVCC until a reading exceeds 600, then analogReference(INTERNAL): the next reading
    (1.1 V reference, the divider above it) is 1023 and opens; no full-scale warning, since
    the readings before the switch were not full scale."""
    p = no_override(board)
    res, brain = simulate_cosim(p, elf=elf(fw_cache, "aref_switch"), record=False,
                                stop_kinds=("release.clear",))
    first_internal = next(i for i, (_, mv) in enumerate(brain.adc_log) if mv == 1100)
    assert first_internal > 1
    before = brain.adc_log[first_internal - 1][1]
    assert 600 * 5000 / 1024 <= before < 700 * 5000 / 1024  # that one made it switch
    t_sample = brain._temp_t[first_internal]
    dt = brain.first_open_cmd_s - t_sample
    assert 11.5 * ADC_CLOCK_S <= dt <= 11.5 * ADC_CLOCK_S + CODE_AFTER_RESULT_S
    assert brain.adc_counts[1] < brain.adc_counts[0]
    assert brain.run_warnings() == []
    # Judged against today's reference alone, the old samples would all look saturated.
    assert adc_warnings(brain.adc_log, 0, 1100) != []


def test_eeprom_log_in_loop_holds_the_readings_and_is_warned(fw_cache, board):
    """EEPROM.write of every reading (ring of 256 bytes), opening above 700: the EEPROM
    holds the last readings / 4 and the opening follows the first reading above. simavr
    1.6 completes a write at once where the chip takes 3.3 ms and the next write waits, so
    the loop's period here is not the chip's: a warning says so (and the test asserts
    nothing that depends on that period)."""
    p = no_override(board)
    res, brain = simulate_cosim(p, elf=elf(fw_cache, "eeprom_loop"), record=False,
                                stop_kinds=("release.clear",))
    k, samples = first_sample_above(brain, p)
    mine = [mv for ch, mv in brain.adc_log if ch == 0]
    codes = [min(1023, mv * 1023 // 5000) for mv in mine]  # simavr's code from its mV
    ee = brain.mcu.eeprom(256)
    n = len(codes)
    assert [ee[i % 256] for i in range(n - 256, n)] == [c >> 2 for c in codes[-256:]]
    dt = brain.first_open_cmd_s - samples[k][0]
    assert 11.5 * ADC_CLOCK_S <= dt <= 11.5 * ADC_CLOCK_S + CODE_AFTER_RESULT_S + 200 * CYCLE_S
    # Every write but the first came within 3.3 ms of the one before.
    assert brain.mcu.eeprom_waits[0] == n - 1
    [line] = brain.run_warnings()
    assert line.startswith(f"the firmware accessed the EEPROM {n - 1} times within 3.3 ms")


def test_the_projects_settings_saved_at_boot_are_not_warned(firmware, board):
    """The project's sketch saves its settings record at boot (a fresh EEPROM): a dozen
    back-to-back writes long before the contact, not told."""
    from reflexsim.mcu.diagnose import eeprom_warnings

    p = no_override(board)
    _, brain = simulate_cosim(p, elf=firmware.elf, record=False, until="duration",
                              stop_kinds=("brain.detect",))
    n, _, last = brain.mcu.eeprom_waits
    assert n > 0 and last / F_CPU < p.scenario.contact_s
    assert eeprom_warnings(brain.mcu, 0.0) != []  # counted from the start, it would be
    assert eeprom_warnings(brain.mcu, brain.contact_s) == []


def test_portd_write_changes_both_bridge_pins_in_one_instruction(fw_cache, board):
    """PORTD written directly: 01 (close) at set-up, then 10 (open) in one store; the board
    sees D5 and D6 change at the same cycle, the bridge forward from its propagation delay
    (``hbridge.t_prop_s``) on."""
    p = no_override(board)
    res, brain = simulate_cosim(p, elf=elf(fw_cache, "portd_direct"),
                                stop_kinds=("release.clear",))
    t_open = brain.first_open_cmd_s
    (t5, v5), = [(t, v) for t, v in _changes(res.trace, "cmd1") if t >= t_open]
    (t6, v6), = [(t, v) for t, v in _changes(res.trace, "cmd2") if t >= t_open]
    assert (v5, v6) == (1.0, 0.0) and t5 == t6 == t_open
    c5 = [c.cycle for c in brain.pin_log if c.pin == "D5" and c.level == 1]
    c6 = [c.cycle for c in brain.pin_log if c.pin == "D6" and c.level == 0]
    assert c5[-1] == c6[-1]
    states = [(e.t_s, e.data["state"]) for e in res.events.of_kind("bridge.state")]
    t_bridge = t_open + p.hbridge.t_prop_s
    # One instruction wrote both pins: the board takes them at once (Simulator.set_pins),
    # so the bridge goes reverse -> forward with no zero-length brake between.
    assert [st for _, st in states] == ["reverse", "forward"], states
    assert states[-1][0] == pytest.approx(t_bridge, abs=CYCLE_S)
    k, samples = first_sample_above(brain, p)
    dt = t_open - samples[k][0]
    assert 11.5 * ADC_CLOCK_S <= dt <= 11.5 * ADC_CLOCK_S + CODE_AFTER_RESULT_S


def test_runaway_pc_is_one_line_exit_2(fw_cache, monkeypatch, capsys):
    """A call through an unset function pointer (0xFFFF, past the flash): one line naming
    it, exit 2, in race and in serve."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    for cmd in (["race", "--engine", "cosim"],
                ["serve", "--pty", "--fast", "--duration", "2", "--no-control",
                 "--place-now"]):
        assert main([*cmd, "--sketch", str(SKETCHES / "null_call")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "firmware crashed at t = " in err, err
        assert "program counter leaves the flash" in err and "function pointer" in err



def test_null_pointer_call_restarts_the_sketch_without_a_reset(fw_cache, board):
    """A call through a null pointer jumps to the reset vector: not a reset (no warning, the
    IO registers keep their values, so the pins stay driven), but setup() runs again, and
    from the first reading above 600 on after every reading: each restart prints and flushes
    "boot" (6 bytes), then converts once (13 ADC clocks)."""
    from itertools import pairwise

    from .test_user_sketches import UART_BYTE_S

    #: The C start-up and init() (about 0.1 ms, cosim's micros() lag), Serial.begin and
    #: five pin calls: under 0.15 ms.
    startup_s = 0.15e-3
    p = no_override(board, duration_s=0.6)
    _, brain = simulate_cosim(p, elf=elf(fw_cache, "null_restart"), record=False,
                              until="duration")
    boots = [t for t, line in brain.lines if line == "boot"]
    assert len(boots) > 100
    gaps = [b - a for a, b in pairwise(boots[1:])]
    lo = 6 * UART_BYTE_S + 13 * ADC_CLOCK_S
    assert lo <= min(gaps) and max(gaps) <= lo + startup_s, (min(gaps), max(gaps))
    assert brain.resets_s == [] and brain.run_warnings() == []
    # The pins were set once: every later setup() writes the levels they already have.
    assert len([c for c in brain.pin_log if not c.external]) == 3
