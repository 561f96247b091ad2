"""The real firmware as the brain of the behavioural board (co-simulation)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.cosim import simulate_cosim
from reflexsim.params import BoardParams, with_value
from reflexsim.race import run_race_cosim

#: The issue's requirement on the firmware's threshold (°C). Contributions: table chords
#: (< 0.07 K), one ADC code (~0.12 K near 40 °C) and the 4-sample average's lag (~0.05 K
#: at ~30 K/s of heating).
THRESHOLD_ATOL_C = 0.5
#: Paper, Fig. 4: the reflex moves the fingers at least twice as fast.
MIN_SPEEDUP_MOTION = 2.0


@pytest.fixture(scope="module")
def race(fw_cache, monkeypatch_module):
    monkeypatch_module.setenv("REFLEXSIM_CACHE", str(fw_cache))
    return run_race_cosim(BoardParams())


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


def test_race_both_paths_release(race):
    assert race["engine"] == "cosim"
    for path in ("reflex", "brain"):
        assert race[path]["release_s"] is not None, race[path]
        assert race[path]["drive_s"] >= race[path]["trip_s"]
    assert race["speedup_motion"] >= MIN_SPEEDUP_MOTION
    assert race["reflex"]["release_s"] < race["brain"]["release_s"]


def test_firmware_threshold_met(race):
    assert abs(race["brain"]["trip_temp_c"] - BoardParams().brain.threshold_c) \
        <= THRESHOLD_ATOL_C


@pytest.mark.parametrize("threshold_c", [35.0, 45.0], ids=["35C", "45C"])
def test_threshold_from_params(fw_cache, threshold_c):
    p = with_value(BoardParams(), "brain.threshold_c", threshold_c)
    p = replace(p, hbridge=replace(p.hbridge, override_enabled=False),
                scenario=replace(p.scenario, duration_s=1.3))
    res, _ = simulate_cosim(p, elf=build_firmware(p, cache=fw_cache).elf, record=False)
    detect = res.events.first("brain.detect")
    assert detect is not None and detect.source == "firmware"
    assert abs(detect.data["temp_bead_c"] - threshold_c) <= THRESHOLD_ATOL_C


def test_ambient_object_never_released(fw_cache):
    p = BoardParams()
    p = replace(p, scenario=replace(p.scenario, object_temp_c=p.scenario.ambient_c,
                                    duration_s=1.0))
    res, brain = simulate_cosim(p, elf=build_firmware(p, cache=fw_cache).elf, record=False)
    assert any("# reflex_gripper" in line for _, line in brain.lines)
    for kind in ("brain.detect", "brain.release_cmd", "reflex.fired", "release.clear"):
        assert not res.events.has(kind), kind


def test_555_reset_only_after_comparator_release(fw_cache, tmp_path):
    # Fast cooling in air so the comparator releases within a short run.
    p = BoardParams()
    p = replace(p, thermal=replace(p.thermal, tau_air_s=0.3),
                scenario=replace(p.scenario, duration_s=2.0))
    res, _ = simulate_cosim(p, elf=build_firmware(p, cache=fw_cache).elf, record=False)
    ev = res.events
    fired = ev.first("reflex.fired")
    sensed = ev.first("brain.reflex_sensed")
    reset = ev.first("monostable.reset")
    rel = ev.first("monostable.reset_release")
    comp_release = ev.first("comparator.release")
    assert None not in (fired, sensed, reset, rel, comp_release)
    assert sensed.source == "firmware" and sensed.t_s >= fired.t_s - 1e-3
    assert reset.t_s >= sensed.t_s + p.brain.reset_delay_s
    assert rel.t_s > comp_release.t_s
    # After handing back, the 555 does not re-fire (its trigger is no longer held low).
    assert not [e for e in ev.of_kind("monostable.fire") if e.t_s > rel.t_s]


def test_events_merged_on_one_time_base(fw_cache):
    p = BoardParams()
    p = replace(p, scenario=replace(p.scenario, duration_s=1.0),
                hbridge=replace(p.hbridge, override_enabled=False))
    res, _ = simulate_cosim(p, elf=build_firmware(p, cache=fw_cache).elf, record=False)
    times = [e.t_s for e in res.events]
    assert times == sorted(times)
    sources = {e.source for e in res.events}
    assert {"board", "firmware"} <= sources
    cmd = res.events.first("brain.release_cmd")
    # The bridge goes forward within one PWM period (1.024 ms) of the firmware's command.
    fwd = next(e for e in res.events.of_kind("bridge.state")
               if e.t_s >= cmd.t_s - 1e-5 and e.data["state"] == "forward")
    assert fwd.t_s - cmd.t_s <= 1.1e-3


def test_race_vcd(fw_cache, tmp_path, monkeypatch):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    p = replace(BoardParams(), scenario=replace(BoardParams().scenario, duration_s=0.9))
    out = run_race_cosim(p, vcd_path=tmp_path / "race.vcd")
    text = (tmp_path / "race.vcd").read_text()
    for name in ("reflex_cmd2", "brain_cmd2", "reflex_override", "brain_reset_n"):
        assert f" {name} $end" in text
    assert out["engine"] == "cosim"
    from reflexsim.mcu.vcd import read_vcd

    vcd = read_vcd(tmp_path / "race.vcd")
    assert "$var real 64 " in text and " reflex_v_div $end" in text
    # After setup() (its pinMode/digitalWrite at start-up, under 1 ms), the board's bridge
    # commands follow the MCU pins edge for edge, at the pins' cycle stamps.
    setup_ps = 10**9
    for run in ("reflex", "brain"):
        for pin in ("cmd1", "cmd2", "reset_n"):
            mcu = [c for c in vcd[f"reflexsim.{run}_mcu_{pin}"] if c[0] > setup_ps]
            board = [c for c in vcd[f"reflexsim.{run}_{pin}"] if c[0] > setup_ps]
            assert mcu == board and (pin != "cmd2" or len(mcu) > 10), (run, pin)


#: Issue 4: the behavioural brain must detect and drive within 1 ms of the real firmware.
#: The residual is the firmware's loop phase (its first tick follows setup() and its banner)
#: and the 4 µs micros() resolution; both are below one 1 ms sample period.
CALIBRATION_ATOL_S = 1e-3


def test_behavioural_brain_is_calibrated_against_the_firmware(race):
    from reflexsim.race import run_race

    model = run_race(BoardParams(), record=False).to_dict()
    for key in ("trip_s", "drive_s", "release_s"):
        assert model["brain"][key] == pytest.approx(race["brain"][key], abs=CALIBRATION_ATOL_S)
    # The reflex path is the same analog board in both engines.
    assert model["reflex"] == race["reflex"]


#: The sketch polls its release sensor once per pass of loop(), which an analogRead (104 µs)
#: and a UART line can hold up: 0.3 ms.
RELEASE_POLL_MAX_S = 3e-4
#: micros() counts in 4 µs steps (Timer0 at 16 MHz / 64); two stamps are compared.
MICROS_RESOLUTION_S = 8e-6
#: The Q-sense stamp the offset is taken from comes from the INT0 handler: the interrupt's
#: response (4 cycles), the core's ISR prologue and the call through its handler pointer
#: (under 80 cycles, 5 µs) after the edge.
INT0_STAMP_S = 80 / 16e6


def test_firmware_reports_the_release_sensor(fw_cache, monkeypatch):
    """The emulated board raises the release-sensor input when the fingers clear the object;
    the sketch's ``EV release`` (``brain.release_sensed``) follows within its polling time."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    p = replace(BoardParams(), scenario=replace(BoardParams().scenario, duration_s=1.0))
    res, _ = simulate_cosim(p, elf=build_firmware(p, cache=fw_cache).elf, record=False,
                            until="duration")
    clear = res.events.first("release.clear")
    sensed = res.events.first("brain.release_sensed")
    assert clear is not None and sensed is not None
    # The sketch's micros() starts in init(), after the C start-up: its clock trails the
    # board's by a constant, seen on the Q-sense edge it stamps in its interrupt.
    offset = res.events.first("brain.reflex_sensed").t_s - res.events.first("override.on").t_s
    assert -MICROS_RESOLUTION_S - INT0_STAMP_S <= sensed.t_s - clear.t_s - offset \
        <= RELEASE_POLL_MAX_S + MICROS_RESOLUTION_S
