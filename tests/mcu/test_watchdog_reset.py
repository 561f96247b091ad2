"""An MCU reset seen by the co-simulated board: after the watchdog fires, the ATmega's pins
are inputs (high-impedance) and the board's inputs take the levels they have while nothing
drives them (the paper's board: bridge inputs high, brake; the 555's RESET high, armed),
not the levels the pins had before the reset.

``tests/mcu/data/sketches/watchdog_release`` closes the gripper (bridge 01) with the reflex
disarmed (RESET low), enables the 60 ms watchdog and never feeds it; after the reset it
leaves every pin an input.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.cosim import SETUP_WINDOW_S, replay_free_running, simulate_cosim
from reflexsim.params import BoardParams
from reflexsim.simulation import simulate

SKETCHES = Path(__file__).resolve().parent / "data" / "sketches"
F_CPU = 16_000_000
#: WDTO_60MS: 8192 periods of the 128 kHz watchdog oscillator (ATmega328P datasheet,
#: table 10-3), simavr counts them in CPU cycles: 64 ms after wdt_enable().
WDT_60MS_S = 8192 / 128_000
#: wdt_enable() follows the last pin set-up call after Serial.println has queued its line
#: (a few hundred cycles): within 0.1 ms.
ENABLE_AFTER_LAST_PIN_S = 0.1e-3


@pytest.fixture(scope="module")
def wdt_elf(fw_cache) -> Path:
    return build_firmware(BoardParams(), cache=fw_cache,
                          sketch_dir=SKETCHES / "watchdog_release").elf


def _changes(trace, name: str) -> list[tuple[float, float]]:
    v = np.asarray(trace[name])
    i = np.nonzero(np.diff(v))[0] + 1
    return [(float(trace.t_s[k]), float(v[k])) for k in i]


def test_after_the_watchdog_reset_the_board_sees_undriven_pins(wdt_elf):
    p = BoardParams()
    p = replace(p, scenario=replace(p.scenario, duration_s=0.15))
    res, brain = simulate_cosim(p, elf=wdt_elf, until="duration")
    assert [line for _, line in brain.lines] == ["closing", "watchdog reset"]
    assert brain.undriven == {"cmd1": True, "cmd2": True, "reset_n": True}
    assert len(brain.resets_s) == 1
    t_reset = brain.resets_s[0]
    last_pin_s = max(c.cycle for c in brain.pin_log if not c.external) / F_CPU
    assert WDT_60MS_S + last_pin_s <= t_reset <= WDT_60MS_S + last_pin_s \
        + ENABLE_AFTER_LAST_PIN_S
    # The set-up (RESET low, bridge 01) reaches the board at the end of its window; the reset
    # puts cmd1 and RESET back high at its own cycle; cmd2 was high all along.
    setup_end = brain.pin_log[0].cycle / F_CPU + SETUP_WINDOW_S
    exact = 1.0 / F_CPU  # the board applies an MCU edge at its cycle stamp
    for name in ("cmd1", "reset_n", "in1"):
        (t0, v0), (t1, v1) = _changes(res.trace, name)
        assert (v0, v1) == (0.0, 1.0), name
        assert t0 == pytest.approx(setup_end, abs=exact)
        assert t1 == pytest.approx(t_reset, abs=exact)
    assert _changes(res.trace, "cmd2") == [] and _changes(res.trace, "in2") == []
    assert res.events.first("monostable.reset_release").t_s == pytest.approx(t_reset,
                                                                              abs=exact)
    # After the reset nothing drives the pins: the MCU's own registers say inputs.
    for pin in ("D5", "D6", "D7"):
        assert not brain.mcu.is_output(pin) and brain.mcu.was_output(pin)
    # ... and the sketch did drive its pin map: no "never makes D5 an output" warning.
    assert not [w for w in brain.run_warnings() if "never makes" in w]
    assert [w for w in brain.run_warnings() if w.startswith("the MCU reset")] == [
        f"the MCU reset at t = {t_reset:.6f} s (its watchdog, or another reset): from each "
        "reset its pins were inputs and the board held its undriven levels (cmd1 high, cmd2 "
        "high, reset_n high) until the firmware drove them again"]


def test_the_reset_rearms_the_reflex_which_then_releases_on_time(wdt_elf):
    """RESET held low until the watchdog fired at 64 ms, long before contact: the reflex is
    armed again and trips and releases at the times of the behavioural board without a brain
    (the MCU pins undriven: brake, RESET high), which is what the reset left."""
    p = BoardParams()
    res, brain = simulate_cosim(p, elf=wdt_elf, stop_kinds=("release.clear",))
    ref = simulate(p, brain=False, record=False)  # no brain: the pins hold brake
    assert brain.resets_s and brain.resets_s[0] < p.scenario.contact_s
    for kind in ("reflex.fired", "release.clear"):
        assert res.events.first(kind) is not None, kind
        # The same closed-form flows and guards: equal to the solver's own precision.
        assert res.events.first(kind).t_s == pytest.approx(ref.events.first(kind).t_s,
                                                           rel=1e-12, abs=1e-12)
    assert brain.first_open_cmd_s is None  # the brain never opened: the reflex did


def test_the_q_sense_input_keeps_its_level_across_resets(fw_cache):
    """The board drives D2 with the 555's Q; a reset clears simavr's PIN registers, but the
    pin still reads the board's level: each boot after the reflex fired (Q high, held while
    the object is hot) reads 1, each boot before it 0."""
    p = BoardParams()
    p = replace(p, scenario=replace(p.scenario, duration_s=0.85))
    e = build_firmware(p, cache=fw_cache, sketch_dir=SKETCHES / "watchdog_qsense").elf
    res, brain = simulate_cosim(p, elf=e, until="duration", record=False)
    t_fired = res.events.first("reflex.fired").t_s
    boots = [(t, line) for t, line in brain.lines if line.startswith("q=")]
    before = [line for t, line in boots if t < t_fired]
    after = [line for t, line in boots if t > t_fired + 1e-3]  # Q rises within the 555's
    assert len(brain.resets_s) >= 40                           # 0.3 µs; a boot's read < 1 ms
    assert before and set(before) == {"q=0"}
    assert after and set(after) == {"q=1"}
    # The free-running replay of the recorded stimulus (the benchmarks' reference) resets
    # at the same cycles and drives the same pins: the reset is the MCU's, not the host's.
    m = replay_free_running(e, brain, p.scenario.duration_s)
    assert [c / F_CPU for c in m.resets] == brain.resets_s
    mine = [(c.cycle, c.pin, c.level) for c in brain.pin_log if not c.external]
    assert [(c.cycle, c.pin, c.level) for c in m.pin_changes if not c.external] == mine
    text = bytes(b.value for b in m.uart_out).decode("latin-1")
    assert [ln.rstrip("\r") for ln in text.split("\n")[:-1]] == [ln for _, ln in brain.lines]


def test_serve_places_an_object_on_a_board_whose_mcu_has_reset(wdt_elf):
    """``serve``: a new board session (an object placed) after the watchdog reset starts
    from the undriven levels, not from the levels the pins had before the reset (nor from
    their zeroed PORT bits)."""
    from reflexsim.mcu.serve import SLICE_S, EmulatedNano, Scenario

    n = EmulatedNano(BoardParams(), wdt_elf, Scenario(60.0, 25.0, 0.05))
    while n.t_s < 0.03:  # set-up done, before the reset
        n.advance(min(n.t_s + SLICE_S, 0.03))
    assert (n.sim.pin_level("cmd1"), n.sim.pin_level("reset_n")) == (False, False)
    n.place()
    assert (n.sim.pin_level("cmd1"), n.sim.pin_level("reset_n")) == (False, False)
    while n.t_s < 0.1:
        n.advance(min(n.t_s + SLICE_S, 0.1))
    assert n.brain.resets_s
    n.place()
    assert all(n.sim.pin_level(k) for k in ("cmd1", "cmd2", "reset_n"))
    warned = n.new_warnings()
    assert not [w for w in warned if "never makes" in w]
    assert [w for w in warned if w.startswith("the MCU reset at t = 0.0642")], warned
    assert n.new_warnings() == []  # each line once


def test_race_cli_tells_of_the_reset(fw_cache, monkeypatch, capsys):
    import json

    from reflexsim.cli import main

    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    assert main(["race", "--engine", "cosim", "--json", "--sketch",
                 str(SKETCHES / "watchdog_qsense"), "--duration", "0.1"]) == 0
    out = json.loads(capsys.readouterr().out)
    lines = [w for w in out["warnings"] if "the MCU reset at t = " in w]
    # Both runs reset alike within 0.1 s (the object is not touched yet): one line.
    assert len(lines) == 1 and " and 5 more (its watchdog" in lines[0], lines
